// `trowel serve` (server/serve_command.cc, server/unix_socket.cc) as a process: health and
// reflection, the socket's mode, stopping on SIGTERM and SIGINT with calls in flight, restarting
// over a stale socket, refusing a live one.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <atomic>
#include <thread>

#include "tests/server/client.h"
#include "tests/server/serve_process.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel {
namespace {

using testing::Connect;
using testing::CoverageRequest;
using testing::FileExists;
using testing::ServeProcess;
using testing::TempDir;

TEST(Serve, HealthIsServingAndReflectionListsTheServices) {
  TempDir dir;
  ServeProcess server(dir.File("t.sock"));
  ASSERT_TRUE(server.WaitServing()) << server.Stderr();
  const auto channel = Connect(server.socket());
  EXPECT_EQ(testing::HealthStatus(channel), 1);  // SERVING
  // ServerReflectionRequest{list_services: ""}: field 7, length-delimited, empty.
  std::vector<std::string> responses;
  const grpc::Status status =
      testing::RawCall(channel, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                       std::string("\x3a\x00", 2), 2.0, &responses);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(responses.size(), 1u);
  for (const char* service : {"trowel.v1.Planning", "grpc.health.v1.Health"})
    EXPECT_NE(responses[0].find(service), std::string::npos) << service;
  EXPECT_NE(server.Stdout().find("listening on unix:" + server.socket()), std::string::npos);
}

TEST(Serve, TheSocketIsCreatedWithMode0660) {
  TempDir dir;
  ServeProcess server(dir.File("t.sock"));
  ASSERT_TRUE(server.WaitServing()) << server.Stderr();
  struct stat info {};
  ASSERT_EQ(::stat(server.socket().c_str(), &info), 0);
  EXPECT_TRUE(S_ISSOCK(info.st_mode));
  EXPECT_EQ(info.st_mode & 07777, 0660u);
}

// SIGTERM while a plan is in flight: the call is finished (the grace period is long enough),
// then the server exits 0 and removes its socket.
TEST(Serve, SigtermFinishesTheCallInFlightThenExits) {
  TempDir dir;
  ServeProcess server(dir.File("t.sock"), {"--grace-s", "30"});
  ASSERT_TRUE(server.WaitServing()) << server.Stderr();
  const auto stub = v1::Planning::NewStub(Connect(server.socket()));
  bool signalled = false;
  const testing::PlanCall call =
      testing::PlanCoverage(*stub, CoverageRequest("maps/rectangle.geojson"), 60.0,
                            [&](const v1::PlanProgress&, grpc::ClientContext&) {
                              if (!signalled) server.Signal(SIGTERM);
                              signalled = true;
                            });
  EXPECT_TRUE(signalled);
  EXPECT_TRUE(call.status.ok()) << call.status.error_message();
  EXPECT_TRUE(call.plan.has_value());
  EXPECT_EQ(server.WaitExit(10.0), 0) << server.Stderr();
  EXPECT_FALSE(FileExists(server.socket()));
  EXPECT_NE(server.Stderr().find("SIGTERM"), std::string::npos) << server.Stderr();
}

// SIGTERM while a long plan is in flight: as soon as health says NOT_SERVING a new call is
// refused with UNAVAILABLE, while the plan in flight goes on and is delivered whole.
TEST(Serve, SigtermRefusesNewCallsWhileTheCallInFlightFinishes) {
  TempDir dir;
  ServeProcess server(dir.File("t.sock"), {"--grace-s", "120"});
  ASSERT_TRUE(server.WaitServing()) << server.Stderr();
  const auto stub = v1::Planning::NewStub(Connect(server.socket()));
  int health_after_signal = -1;
  grpc::Status refused;
  v1::PlanCoverageRequest request = CoverageRequest("maps/warehouse_bay.geojson");
  const testing::PlanCall call = testing::PlanCoverage(
      *stub, request, 300.0, [&](const v1::PlanProgress&, grpc::ClientContext&) {
        if (health_after_signal != -1) return;
        server.Signal(SIGTERM);
        // A new connection, as a new client would open.
        const auto other = Connect(server.socket());
        do health_after_signal = testing::HealthStatus(other, 5.0);
        while (health_after_signal == 1);
        v1::PlanRouteRequest route;
        route.set_site_geojson(testing::ReadFile(testing::SourcePath("maps/rectangle.geojson")));
        grpc::ClientContext context;
        v1::Route response;
        refused = v1::Planning::NewStub(other)->PlanRoute(&context, route, &response);
      });
  EXPECT_EQ(health_after_signal, 2);  // NOT_SERVING
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAVAILABLE) << refused.error_message();
  EXPECT_EQ(refused.error_message(), "PlanRoute: the server is shutting down");
  EXPECT_TRUE(call.status.ok()) << call.status.error_message();
  EXPECT_TRUE(call.plan.has_value());
  EXPECT_EQ(server.WaitExit(30.0), 0) << server.Stderr();
  EXPECT_FALSE(FileExists(server.socket()));
}

// SIGINT while a long plan is in flight: past the grace period the call is cancelled, the
// planner stops, and the server exits 0. (How soon after the signal is a figure of
// tests/benchmarks/server_benchmark.cc; the 30 s here only keeps a hang from passing.)
TEST(Serve, SigintCancelsACallLeftAfterTheGracePeriod) {
  TempDir dir;
  ServeProcess server(dir.File("t.sock"), {"--grace-s", "0.2"});
  ASSERT_TRUE(server.WaitServing()) << server.Stderr();
  const auto stub = v1::Planning::NewStub(Connect(server.socket()));
  bool signalled = false;
  const testing::PlanCall call =
      testing::PlanCoverage(*stub, CoverageRequest("maps/warehouse_bay.geojson"), 300.0,
                            [&](const v1::PlanProgress& p, grpc::ClientContext&) {
                              if (!signalled && p.stage().rfind("pass", 0) == 0) {
                                signalled = true;
                                server.Signal(SIGINT);
                              }
                            });
  ASSERT_TRUE(signalled);
  EXPECT_FALSE(call.status.ok());
  EXPECT_FALSE(call.plan.has_value());
  EXPECT_EQ(server.WaitExit(30.0), 0) << server.Stderr();
  EXPECT_NE(server.Stderr().find("1 call(s) still running after 0.2 s: cancelling them"),
            std::string::npos)
      << server.Stderr();
  EXPECT_FALSE(FileExists(server.socket()));
}

TEST(Serve, RestartsOverTheStaleSocketOfADeadServer) {
  TempDir dir;
  const std::string socket = dir.File("t.sock");
  {
    ServeProcess dead(socket);
    ASSERT_TRUE(dead.WaitServing()) << dead.Stderr();
    dead.Signal(SIGKILL);
    EXPECT_EQ(dead.WaitExit(10.0), -1);
  }
  ASSERT_TRUE(FileExists(socket)) << "SIGKILL leaves the socket file behind";
  ServeProcess server(socket);
  ASSERT_TRUE(server.WaitServing()) << server.Stderr();
  EXPECT_NE(server.Stderr().find("removed the stale socket"), std::string::npos) << server.Stderr();
}

TEST(Serve, RefusesASocketALiveServerAnswersOn) {
  TempDir dir;
  ServeProcess first(dir.File("t.sock"));
  ASSERT_TRUE(first.WaitServing()) << first.Stderr();
  ServeProcess second(dir.File("t.sock"));
  EXPECT_EQ(second.WaitExit(10.0), 1);
  EXPECT_EQ(second.Stderr(), "error: unix:" + first.socket() +
                                 ": another server is answering on this socket; not starting\n");
  EXPECT_EQ(testing::HealthStatus(Connect(first.socket())), 1) << "the first one still serves";
}

TEST(Serve, RefusesAPathThatIsNotASocket) {
  TempDir dir;
  const std::string path = dir.Write("notes.txt", "keep me");
  ServeProcess server(path);
  EXPECT_EQ(server.WaitExit(10.0), 1);
  EXPECT_NE(server.Stderr().find("exists and is not a socket"), std::string::npos)
      << server.Stderr();
  EXPECT_EQ(testing::ReadFile(path), "keep me");
}

}  // namespace
}  // namespace trowel
