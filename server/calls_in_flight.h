// The calls `trowel serve` has in flight, counted until gRPC is done with each, so that on
// SIGTERM/SIGINT the server can wait for them before it tells its clients it is going away.
//
// Why wait before grpc::Server::Shutdown: Shutdown sends each connection a GOAWAY at once, and
// a connection that has had its GOAWAY is closed by gRPC the moment the last frame of its last
// call is written. A client still reading that call's response (a plan is megabytes) then writes
// a WINDOW_UPDATE or a ping into a closed socket, gets EPIPE, and its gRPC fails the call it
// has not finished reading with UNAVAILABLE "Broken pipe", though the server sent all of it.
// Calling Shutdown only once no call is in flight puts the GOAWAY, and the ping gRPC's graceful
// GOAWAY waits an answer to, after the last response on the wire: the client answers the ping
// only once it has read everything before it, so the connection closes after the call is
// complete at both ends. (gRPC 1.51 as Debian ships it, src/core/ext/transport/chttp2/transport/
// chttp2_transport.cc: remove_stream closes the transport, "Last stream closed after sending
// GOAWAY", once its last stream ends after the final GOAWAY; the class GracefulGoaway sends that
// final GOAWAY when the client answers its ping.)
//
// A call is counted from the moment gRPC hands it to the server to the destruction of its
// context, which comes after its status has been handed to the transport: the count is made by
// a server interceptor, whose life is the call's. Counting in the service's methods would stop
// before the status is sent, so the GOAWAY could still overtake it.
#pragma once

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/server_interceptor.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>

namespace trowel::server {

class CallsInFlight {
 public:
  // For ServerBuilder::experimental().SetInterceptorCreators; must not outlive this object.
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> Counter();
  // Waits until no call is in flight or `deadline` passes; true if none is.
  bool WaitForNone(std::chrono::system_clock::time_point deadline);
  int count();

 private:
  friend class CountingInterceptor;
  void Enter();
  void Leave();

  std::mutex mutex_;
  std::condition_variable none_;
  int calls_ = 0;
};

}  // namespace trowel::server
