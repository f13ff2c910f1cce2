#include "server/service.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "coverage/region.h"
#include "dynamics/calibration.h"
#include "planner/plan.h"
#include "planner/routes.h"
#include "server/inputs.h"
#include "server/job_io.h"
#include "server/messages.h"
#include "server/output.h"
#include "server/rest_inputs.h"
#include "server/site_import.h"

namespace trowel::server {
namespace {

using Clock = std::chrono::steady_clock;

// A request beyond one of the ServiceLimits.
class LimitExceeded : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Whether a call should stop: its client cancelled, the server is shutting down (gRPC cancels
// the calls left at the end of the grace period), or its deadline passed. gRPC cancels a call
// whose deadline passed too; looking at the deadline as well does not wait for that.
class CallState {
 public:
  explicit CallState(grpc::ServerContext* context) : context_(context) {}
  bool DeadlinePassed() const { return std::chrono::system_clock::now() > context_->deadline(); }
  bool Stopped() const { return DeadlinePassed() || context_->IsCancelled(); }
  grpc::Status StoppedStatus(const std::string& what) const {
    if (DeadlinePassed())
      return {grpc::StatusCode::DEADLINE_EXCEEDED, what + ": deadline exceeded"};
    return {grpc::StatusCode::CANCELLED, what + ": cancelled"};
  }

 private:
  grpc::ServerContext* context_;
};

// Holds a worker slot for the scope of a call's work.
class SlotGuard {
 public:
  SlotGuard(WorkerSlots* slots, const CallState& call)
      : slots_(slots), held_(slots->Acquire([&call] { return call.Stopped(); })) {}
  ~SlotGuard() {
    if (held_) slots_->Release();
  }
  SlotGuard(const SlotGuard&) = delete;
  SlotGuard& operator=(const SlotGuard&) = delete;
  bool held() const { return held_; }

 private:
  WorkerSlots* slots_;
  bool held_;
};

// Runs a method body and turns our failures into statuses: bad input (the CLI's CommandError)
// → INVALID_ARGUMENT, a limit → RESOURCE_EXHAUSTED, a broken precondition of the library that
// input checks missed → INVALID_ARGUMENT too, anything else → INTERNAL. Never lets an exception
// out into gRPC.
template <typename Body>
grpc::Status Guarded(const char* method, const CallState& call, Body&& body) {
  try {
    return body();
  } catch (const cli::CommandError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  } catch (const LimitExceeded& e) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
  } catch (const planner::PlanCancelled&) {
    return call.StoppedStatus(method);
  } catch (const std::invalid_argument& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  } catch (const std::bad_alloc&) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, std::string(method) + ": out of memory"};
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trowel serve: %s failed: %s\n", method, e.what());
    return {grpc::StatusCode::INTERNAL, std::string(method) + ": " + e.what()};
  }
}

// A call that arrives after the server began to stop.
grpc::Status ShuttingDown(const char* method) {
  return {grpc::StatusCode::UNAVAILABLE, std::string(method) + ": the server is shutting down"};
}

std::string Format(const char* format, double a, double b) {
  char buffer[200];
  std::snprintf(buffer, sizeof buffer, format, a, b);
  return buffer;
}

// The site of a request, checked as `trowel plan` checks a site file, then against the limits.
coverage::Site SiteOf(const std::string& geojson, const ServiceLimits& limits) {
  // A plan's coordinates are the site's: one in lon/lat or another CRS would come back in a
  // local frame the reply cannot name, so such a site is converted first, where the frame is
  // kept (`trowel import`).
  if (cli::GeoJsonNeedsImport(geojson))
    throw cli::CommandError(
        "site: is GeoJSON in longitude/latitude or with a crs; the service plans sites in "
        "metres: convert it with `trowel import` first");
  coverage::Site site = cli::ParseSite(geojson, "site");
  long long vertices = static_cast<long long>(site.pour.outer.points.size());
  for (const coverage::Ring& h : site.pour.holes) vertices += h.points.size();
  for (const coverage::Obstacle& o : site.obstacles) {
    if (o.is_circle()) {
      vertices += coverage::kCircleSides;
      continue;
    }
    vertices += o.polygon.outer.points.size();
    for (const coverage::Ring& h : o.polygon.holes) vertices += h.points.size();
  }
  if (vertices > limits.max_site_vertices)
    throw LimitExceeded(
        Format("site: %.0f vertices; this server takes at most %.0f "
               "(trowel serve --max-site-vertices)",
               static_cast<double>(vertices), limits.max_site_vertices));
  const double area_m2 = coverage::Area(site.pour);
  if (area_m2 > limits.max_site_area_m2)
    throw LimitExceeded(
        Format("site: the pour covers %.1f m2; this server plans at most %.1f m2 "
               "(trowel serve --max-site-area-m2)",
               area_m2, limits.max_site_area_m2));
  return site;
}

void CheckPose(const v1::Pose2& pose, const std::string& name) {
  for (const auto& [key, value] : {std::pair<const char*, double>{"x_m", pose.x_m()},
                                   {"y_m", pose.y_m()},
                                   {"heading_rad", pose.heading_rad()}})
    if (!std::isfinite(value))
      throw cli::CommandError(name + ": " + key + " must be a finite number");
}

coverage::Pose2 PoseOf(const v1::Pose2& pose) {
  return {pose.x_m(), pose.y_m(), pose.heading_rad()};
}

// Progress updates go out when the stage changes, or every 1 % or 250 ms, whichever comes
// first: the planner reports far more often than a client wants to read.
template <typename Update>
class ProgressStream {
 public:
  explicit ProgressStream(grpc::ServerWriter<Update>* writer) : writer_(writer) {}
  // False when the client is gone.
  bool Send(double fraction, const std::string& stage) {
    const auto now = Clock::now();
    if (stage == stage_ && fraction - fraction_ < 0.01 &&
        now - sent_at_ < std::chrono::milliseconds(250))
      return true;
    stage_ = stage;
    fraction_ = fraction;
    sent_at_ = now;
    Update update;
    update.mutable_progress()->set_fraction(fraction);
    update.mutable_progress()->set_stage(stage);
    return writer_->Write(update);
  }

 private:
  grpc::ServerWriter<Update>* writer_;
  std::string stage_ = "\n";  // no stage: the first report goes out
  double fraction_ = 0.0;
  Clock::time_point sent_at_{};
};

}  // namespace

bool WorkerSlots::Acquire(const std::function<bool()>& stopped) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (free_ > 0 && queue_.empty()) {
    --free_;
    return true;
  }
  Waiter me;
  queue_.push_back(&me);
  while (!me.granted) {
    if (stopped()) {
      queue_.erase(std::find(queue_.begin(), queue_.end(), &me));
      return false;
    }
    me.wake.wait_for(lock, std::chrono::milliseconds(10));
  }
  return true;
}

void WorkerSlots::Release() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (queue_.empty()) {
    ++free_;
    return;
  }
  // Straight to the longest waiter: the slot is never free for a newcomer to take.
  Waiter* next = queue_.front();
  queue_.pop_front();
  next->granted = true;
  next->wake.notify_one();
}

std::shared_ptr<const planner::RoutePlanner> RoutePlannerCache::Find(const std::string& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = entries_.begin(); it != entries_.end(); ++it)
    if (it->first == key) {
      entries_.splice(entries_.begin(), entries_, it);
      return entries_.front().second;
    }
  return nullptr;
}

void RoutePlannerCache::Store(const std::string& key,
                              std::shared_ptr<const planner::RoutePlanner> planner) {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.emplace_front(key, std::move(planner));
  if (entries_.size() > capacity_) entries_.pop_back();
}

PlanningService::PlanningService(const ServiceLimits& limits)
    : limits_(limits), slots_(limits.worker_slots) {
  if (limits.worker_slots < 1)
    throw std::invalid_argument("PlanningService: worker_slots must be at least 1");
}

grpc::Status PlanningService::Resume(grpc::ServerContext* context, const v1::ResumeRequest* request,
                                     grpc::ServerWriter<v1::PlanCoverageUpdate>* writer) {
  if (refusing_) return ShuttingDown("Resume");
  const CallState call(context);
  return Guarded("Resume", call, [&]() -> grpc::Status {
    // The order of `trowel resume`: site, plan, options, machine, done, log.
    const coverage::Site site = SiteOf(request->site_geojson(), limits_);
    const cli::InterruptedRun run = cli::ReadInterruptedPlan(request->plan_json(), "plan_json");
    planner::PlanOptions options = run.options;
    const v1::PlanOptions& o = request->options();
    if (o.has_lane_speed_mps()) options.lane_speed_mps = o.lane_speed_mps().value();
    if (o.has_rotation_in_place()) options.rotation_in_place = o.rotation_in_place().value();
    if (o.has_min_coverage()) options.min_coverage = o.min_coverage().value();
    if (o.has_clearance_m()) options.clearance_m = o.clearance_m().value();
    cli::CheckPlanOptions(options, cli::Naming::kField);
    const dynamics::Machine machine = request->has_machine()
                                          ? MachineFromMessage(request->machine(), true, "machine")
                                          : run.machine;
    cli::CheckLaneSpeed(options, machine, cli::Naming::kField);
    std::vector<coverage::PolygonWithHoles> done;
    if (!request->done_geojson().empty())
      done = cli::ReadDonePolygons(request->done_geojson(), "done_geojson", site);
    planner::LogReading reading;
    const planner::Resumption resume =
        cli::ReadResumption(request->log_csv(), "log_csv", run, site, std::move(done), &reading);

    const SlotGuard slot(&slots_, call);
    if (!slot.held()) return call.StoppedStatus("Resume");
    ProgressStream<v1::PlanCoverageUpdate> progress(writer);
    bool client_gone = false;
    planner::Plan plan;
    try {
      plan = planner::PlanRest(site, machine, options, resume,
                               [&](double fraction, const std::string& stage) {
                                 if (call.Stopped()) return false;
                                 if (!progress.Send(fraction, stage)) {
                                   client_gone = true;
                                   return false;
                                 }
                                 return true;
                               });
    } catch (const std::invalid_argument& e) {
      throw cli::CommandError(std::string("log_csv: ") + e.what());
    }
    v1::PlanCoverageUpdate last;
    *last.mutable_plan() = PlanToMessage(plan);
    if (client_gone || !writer->Write(last)) return call.StoppedStatus("Resume");
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::PlanCoverage(grpc::ServerContext* context,
                                           const v1::PlanCoverageRequest* request,
                                           grpc::ServerWriter<v1::PlanCoverageUpdate>* writer) {
  if (refusing_) return ShuttingDown("PlanCoverage");
  const CallState call(context);
  return Guarded("PlanCoverage", call, [&]() -> grpc::Status {
    // The order of `trowel plan`: site, machine, options.
    const coverage::Site site = SiteOf(request->site_geojson(), limits_);
    const dynamics::Machine machine =
        MachineFromMessage(request->machine(), request->has_machine(), "machine");
    const planner::PlanOptions options = PlanOptionsFromMessage(request->options());
    cli::CheckPlanOptions(options, cli::Naming::kField);
    cli::CheckLaneSpeed(options, machine, cli::Naming::kField);

    const SlotGuard slot(&slots_, call);
    if (!slot.held()) return call.StoppedStatus("PlanCoverage");
    ProgressStream<v1::PlanCoverageUpdate> progress(writer);
    bool client_gone = false;
    const planner::Plan plan =
        planner::PlanSite(site, machine, options, [&](double fraction, const std::string& stage) {
          if (call.Stopped()) return false;
          if (!progress.Send(fraction, stage)) {
            client_gone = true;
            return false;
          }
          return true;
        });
    v1::PlanCoverageUpdate last;
    *last.mutable_plan() = PlanToMessage(plan);
    if (client_gone || !writer->Write(last)) return call.StoppedStatus("PlanCoverage");
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::PlanJob(grpc::ServerContext* context,
                                      const v1::PlanJobRequest* request,
                                      grpc::ServerWriter<v1::PlanJobUpdate>* writer) {
  if (refusing_) return ShuttingDown("PlanJob");
  const CallState call(context);
  return Guarded("PlanJob", call, [&]() -> grpc::Status {
    // The job's text, as `trowel job` reads a job file, its site and profiles inline; the site
    // within this server's limits, as PlanCoverage's.
    const nlohmann::json doc = nlohmann::json::parse(request->job_json(), nullptr, false);
    if (doc.is_object() && doc.contains("site") && doc["site"].is_object())
      (void)SiteOf(doc["site"].dump(), limits_);
    const planner::Job job = cli::ParseJob(request->job_json(), "job_json", "", false);
    const SlotGuard slot(&slots_, call);
    if (!slot.held()) return call.StoppedStatus("PlanJob");
    ProgressStream<v1::PlanJobUpdate> progress(writer);
    bool client_gone = false;
    const planner::Schedule schedule =
        planner::ScheduleJob(job, [&](double fraction, const std::string& stage) {
          if (call.Stopped()) return false;
          if (!progress.Send(fraction, stage)) {
            client_gone = true;
            return false;
          }
          return true;
        });
    v1::PlanJobUpdate last;
    *last.mutable_schedule() = cli::ScheduleToMessage(job, schedule);
    if (client_gone || !writer->Write(last)) return call.StoppedStatus("PlanJob");
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::PlanRoute(grpc::ServerContext* context,
                                        const v1::PlanRouteRequest* request, v1::Route* response) {
  if (refusing_) return ShuttingDown("PlanRoute");
  const CallState call(context);
  return Guarded("PlanRoute", call, [&]() -> grpc::Status {
    CheckPose(request->start(), "start");
    CheckPose(request->goal(), "goal");
    // A planner is determined by the site's text, the profile and the margin: the cache key. A
    // text found in the cache was read and checked when it was stored.
    const std::string key = ToJson(request->machine(), false) + '\n' +
                            std::to_string(request->has_margin_m()) + ' ' +
                            ToJson(request->margin_m(), false) + '\n' + request->site_geojson();
    std::shared_ptr<const planner::RoutePlanner> planner = routes_.Find(key);
    std::optional<coverage::Site> site;
    dynamics::Machine machine;
    planner::RouteOptions options;
    if (!planner) {
      site = SiteOf(request->site_geojson(), limits_);
      machine = MachineFromMessage(request->machine(), request->has_machine(), "machine");
      options = planner::RouteOptions::ForMachine(machine);
      if (request->has_margin_m()) options.margin_m = request->margin_m().value();
      std::string error;
      if (!options.IsValid(&error)) throw cli::CommandError(error);
    }

    const SlotGuard slot(&slots_, call);
    if (!slot.held()) return call.StoppedStatus("PlanRoute");
    if (!planner) {
      const auto reach = coverage::ReachableRegion(*site, planner::CoverageFootprintOf(machine));
      if (call.Stopped()) return call.StoppedStatus("PlanRoute");
      planner = std::make_shared<const planner::RoutePlanner>(reach.admissible_centres, options);
      routes_.Store(key, planner);
    }
    *response = RouteToMessage(planner->Plan(PoseOf(request->start()), PoseOf(request->goal()),
                                             request->goal_heading_matters()));
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::Simulate(grpc::ServerContext* context,
                                       const v1::SimulateRequest* request,
                                       v1::SimulateResponse* response) {
  if (refusing_) return ShuttingDown("Simulate");
  const CallState call(context);
  return Guarded("Simulate", call, [&]() -> grpc::Status {
    const dynamics::Machine machine =
        MachineFromMessage(request->machine(), request->has_machine(), "machine");
    dynamics::SimulationOptions options;
    if (request->has_step_s()) options.step_s = request->step_s().value();
    if (request->has_sample_period_s())
      options.sample_period_s = request->sample_period_s().value();
    cli::CheckSimulationOptions(options, cli::Naming::kField);
    CheckPose(request->start(), "start");
    if (request->commands().empty())
      throw cli::CommandError("commands: give at least one held command");

    std::vector<dynamics::HeldCommand> schedule;
    for (int i = 0; i < request->commands_size(); ++i) {
      const v1::HeldCommand& c = request->commands(i);
      const std::string where = "commands[" + std::to_string(i) + "]: ";
      if (c.has_omega1_radps() != c.has_omega2_radps())
        throw cli::CommandError(where + "give both omega1_radps and omega2_radps or neither");
      dynamics::HeldCommand held;
      held.duration_s = c.duration_s();
      held.command = {
          c.theta1_rad(), c.theta2_rad(),
          c.has_omega1_radps() ? c.omega1_radps().value() : machine.disc_speed_radps[0],
          c.has_omega2_radps() ? c.omega2_radps().value() : machine.disc_speed_radps[1]};
      cli::CheckHeldCommand(machine, held, where);
      schedule.push_back(held);
    }
    const auto [steps, samples] = cli::SizeOf(schedule, options);
    if (steps > static_cast<double>(limits_.max_simulation_steps))
      throw LimitExceeded(Format("commands: %.4g simulator steps; this server takes at most %.4g",
                                 steps, static_cast<double>(limits_.max_simulation_steps)));
    if (samples > static_cast<double>(limits_.max_simulation_samples))
      throw LimitExceeded(
          Format("commands: %.4g samples; this server records at most %.4g "
                 "(raise sample_period_s)",
                 samples, static_cast<double>(limits_.max_simulation_samples)));

    const SlotGuard slot(&slots_, call);
    if (!slot.held()) return call.StoppedStatus("Simulate");
    dynamics::State start;
    start.x_m = request->start().x_m();
    start.y_m = request->start().y_m();
    start.heading_rad = request->start().heading_rad();
    const std::vector<dynamics::Sample> result =
        dynamics::Simulate(machine, start, schedule, options);
    if (call.Stopped()) return call.StoppedStatus("Simulate");
    response->mutable_samples()->Reserve(static_cast<int>(result.size()));
    for (const dynamics::Sample& s : result) *response->add_samples() = SampleToMessage(s);
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::Calibrate(grpc::ServerContext* context,
                                        const v1::CalibrateRequest* request,
                                        v1::CalibrateResponse* response) {
  if (refusing_) return ShuttingDown("Calibrate");
  const CallState call(context);
  return Guarded("Calibrate", call, [&]() -> grpc::Status {
    // The order of `trowel calibrate`: profile, options, logs.
    const dynamics::Machine start =
        MachineFromMessage(request->machine(), request->has_machine(), "machine");
    const v1::CalibrationOptions& o = request->options();
    dynamics::CalibrationOptions options;
    if (!o.fit().empty())
      options.fit = cli::ParseFitList({o.fit().begin(), o.fit().end()}, cli::Naming::kField);
    if (o.has_window_s()) options.window_s = o.window_s().value();
    if (o.has_position_sigma_m()) options.position_sigma_m = o.position_sigma_m().value();
    if (o.has_heading_sigma_rad()) options.heading_sigma_rad = o.heading_sigma_rad().value();
    if (o.has_max_iterations()) options.max_iterations = o.max_iterations().value();
    cli::CheckCalibrationOptions(options, cli::Naming::kField);

    std::vector<dynamics::CalibrationRun> runs;
    long long samples = 0;
    for (int i = 0; i < request->logs_size(); ++i) {
      const v1::CalibrationLog& log = request->logs(i);
      const std::string source =
          log.source().empty() ? "logs[" + std::to_string(i) + "]" : log.source();
      runs.push_back(cli::ParseLog(log.csv(), source));
      samples += static_cast<long long>(runs.back().samples.size());
    }
    if (samples > limits_.max_calibration_samples)
      throw LimitExceeded(Format("logs: %.0f samples; this server fits at most %.0f",
                                 static_cast<double>(samples),
                                 static_cast<double>(limits_.max_calibration_samples)));

    const SlotGuard slot(&slots_, call);
    if (!slot.held()) return call.StoppedStatus("Calibrate");
    const dynamics::CalibrationResult result = dynamics::Calibrate(start, runs, options);
    if (call.Stopped()) return call.StoppedStatus("Calibrate");
    dynamics::Machine fitted;
    try {
      fitted = cli::FittedProfile(start, result, cli::Naming::kField);
    } catch (const cli::CommandError& e) {
      // Logs that were read but do not support a fit are not malformed input.
      if (result.status == dynamics::CalibrationStatus::kInvalidInput) throw;
      return {grpc::StatusCode::FAILED_PRECONDITION, e.what()};
    }
    *response->mutable_machine() = MachineToMessage(fitted);
    *response->mutable_report() = ReportToMessage(start, options, result);
    return grpc::Status::OK;
  });
}

}  // namespace trowel::server
