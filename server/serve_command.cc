// `trowel serve`: the planning service (service.h) on a local Unix-domain socket.
//
//   trowel serve --socket PATH [--threads N] [--grace-s S] [--max-message-bytes B]
//                [--max-site-area-m2 A] [--max-site-vertices V]
//
// Lifecycle: check the socket path (unix_socket.h: refuse a live server's socket, remove a stale
// one), block SIGINT and SIGTERM in every thread (so gRPC's threads never take them), start the
// server with the socket created 0660, then wait for a signal in the main thread (sigwait: no
// async-signal-safety concerns). On the signal: health turns NOT_SERVING, new calls are
// refused (UNAVAILABLE), calls in flight get --grace-s to finish, and only once none is left (or
// the grace is over) does gRPC's Shutdown send its GOAWAY: sent earlier, it would have gRPC
// close a connection as soon as its last call's last frame is written, while the client may
// still be reading it (calls_in_flight.h). Calls left after the grace are cancelled; a cancelled
// coverage plan stops at the planner's next poll. The socket file is removed and the process
// exits 0.
#include <grpc/grpc.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "server/calls_in_flight.h"
#include "server/commands.h"
#include "server/output.h"
#include "server/service.h"
#include "server/unix_socket.h"

namespace trowel::cli {
namespace {

struct ServeArgs {
  std::string socket;
  int threads = 0;  // 0: one per core
  double grace_s = 5.0;
  int max_message_bytes = 16 << 20;
  server::ServiceLimits limits;
};

void RunServe(const ServeArgs& a) {
  const int threads = a.threads > 0
                          ? a.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  if (a.threads < 0) throw CommandError("--threads must be at least 1 (0: one per core)");
  if (!std::isfinite(a.grace_s) || a.grace_s < 0.0)
    throw CommandError("--grace-s must be a number of seconds, 0 or more");
  if (a.max_message_bytes < 1024) throw CommandError("--max-message-bytes must be at least 1024");
  if (!(a.limits.max_site_area_m2 > 0.0) || a.limits.max_site_vertices < 3)
    throw CommandError("--max-site-area-m2 must be positive and --max-site-vertices at least 3");
  server::ServiceLimits limits = a.limits;
  limits.worker_slots = threads;

  bool removed_stale = false;
  server::PrepareSocketPath(a.socket, &removed_stale);
  if (removed_stale)
    std::fprintf(stderr, "trowel serve: removed the stale socket %s (no server answered on it)\n",
                 a.socket.c_str());

  // Before any thread exists, so that all of them inherit the mask.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  // One reference to the gRPC library for the life of the process, never released: the last
  // grpc_shutdown (in ~ServerBuilder) joins gRPC's executor threads, which sit out their poll
  // timeout (~10 s) while a client keeps its connection open, and that would hold up the exit.
  grpc_init();
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  server::PlanningService service(limits);
  server::CallsInFlight calls;
  grpc::ServerBuilder builder;
  builder.AddListeningPort("unix:" + a.socket, grpc::InsecureServerCredentials());
  builder.RegisterService(&service);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> counters;
  counters.push_back(calls.Counter());
  builder.experimental().SetInterceptorCreators(std::move(counters));
  builder.SetMaxReceiveMessageSize(a.max_message_bytes);
  // The socket is created by bind() inside BuildAndStart with mode 0777 & ~umask: 0660 from the
  // start, so there is no moment at which others may connect.
  const mode_t old_umask = ::umask(0117);
  std::unique_ptr<grpc::Server> grpc_server = builder.BuildAndStart();
  ::umask(old_umask);
  if (!grpc_server) throw CommandError("unix:" + a.socket + ": cannot listen on this socket");
  ::chmod(a.socket.c_str(), 0660);
  const auto socket_identity = server::FileIdentity(a.socket);
  std::printf("trowel serve: listening on unix:%s (%d worker threads)\n", a.socket.c_str(),
              threads);
  std::fflush(stdout);

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  std::fprintf(stderr,
               "trowel serve: %s: finishing calls in flight (cancelling those left after %g s)\n",
               signal_number == SIGINT ? "SIGINT" : "SIGTERM", a.grace_s);
  // Refusing first: a client that sees NOT_SERVING knows new calls are turned away.
  service.RefuseNewCalls();
  grpc_server->GetHealthCheckService()->Shutdown();
  const auto grace_end = std::chrono::system_clock::now() +
                         std::chrono::duration_cast<std::chrono::system_clock::duration>(
                             std::chrono::duration<double>(a.grace_s));
  if (calls.WaitForNone(grace_end)) {
    // Every call is over at this end: the GOAWAY follows the last response. The time left is
    // for the goodbye (a ping each client answers once it has read all before it), at least 1 s.
    grpc_server->Shutdown(
        std::max(grace_end, std::chrono::system_clock::now() + std::chrono::seconds(1)));
  } else {
    std::fprintf(stderr, "trowel serve: %d call(s) still running after %g s: cancelling them\n",
                 calls.count(), a.grace_s);
    grpc_server->Shutdown(std::chrono::system_clock::now());
  }
  grpc_server->Wait();
  if (server::FileIdentity(a.socket) == socket_identity) ::unlink(a.socket.c_str());
  std::fprintf(stderr, "trowel serve: stopped\n");
}

}  // namespace

void AddServeCommand(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "serve", "Serve planning, routes, simulation and calibration over gRPC on a Unix socket");
  cmd->add_option("--socket", args->socket, "Socket path; the service listens on unix:PATH")
      ->required();
  cmd->add_option("--threads", args->threads,
                  "Calls that compute at once; more wait their turn (default: one per core)");
  cmd->add_option("--grace-s", args->grace_s,
                  "On SIGTERM/SIGINT, time calls in flight get before they are cancelled "
                  "(default 5)");
  cmd->add_option("--max-message-bytes", args->max_message_bytes,
                  "Largest request accepted (default 16 MiB)");
  cmd->add_option("--max-site-area-m2", args->limits.max_site_area_m2,
                  "Largest pour area planned on (default 10000)");
  cmd->add_option("--max-site-vertices", args->limits.max_site_vertices,
                  "Most site vertices accepted (default 10000)");
  cmd->callback([args] { RunServe(*args); });
}

}  // namespace trowel::cli
