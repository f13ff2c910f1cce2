#include "tests/server/client.h"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <chrono>

#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel::testing {

PlanCall PlanCoverage(
    v1::Planning::Stub& stub, const v1::PlanCoverageRequest& request, double timeout_s,
    const std::function<void(const v1::PlanProgress&, grpc::ClientContext&)>& on_progress) {
  grpc::ClientContext context;
  if (timeout_s > 0.0)
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::duration_cast<std::chrono::system_clock::duration>(
                             std::chrono::duration<double>(timeout_s)));
  PlanCall call;
  auto reader = stub.PlanCoverage(&context, request);
  v1::PlanCoverageUpdate update;
  while (reader->Read(&update)) {
    if (call.plan) ++call.updates_after_plan;
    if (update.has_plan()) {
      call.plan = update.plan();
    } else {
      call.progress.push_back(update.progress());
      if (on_progress) on_progress(update.progress(), context);
    }
  }
  call.status = reader->Finish();
  return call;
}

v1::PlanCoverageRequest CoverageRequest(const std::string& site) {
  v1::PlanCoverageRequest request;
  request.set_site_geojson(ReadFile(SourcePath(site)));
  return request;
}

template <typename Message>
Message MessageFromJsonFile(const std::string& path) {
  Message message;
  const auto status = google::protobuf::util::JsonStringToMessage(ReadFile(path), &message);
  EXPECT_TRUE(status.ok()) << path << ": " << status.message();
  return message;
}
template v1::Plan MessageFromJsonFile<v1::Plan>(const std::string&);
template v1::Machine MessageFromJsonFile<v1::Machine>(const std::string&);
template v1::CalibrationReport MessageFromJsonFile<v1::CalibrationReport>(const std::string&);
template v1::CoverageOutput MessageFromJsonFile<v1::CoverageOutput>(const std::string&);
template v1::Schedule MessageFromJsonFile<v1::Schedule>(const std::string&);

std::string PlanDifferences(v1::Plan a, v1::Plan b) {
  a.mutable_metrics()->clear_planning_time_s();
  b.mutable_metrics()->clear_planning_time_s();
  google::protobuf::util::MessageDifferencer differencer;
  std::string report;
  differencer.ReportDifferencesToString(&report);
  differencer.Compare(a, b);
  return report.substr(0, 2000);
}

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace trowel::testing
