// A real `trowel serve` in the background for the server tests and benchmark, and raw gRPC calls
// to the standard services (health, reflection) whose stubs Debian does not ship.
//
// The server listens on a socket in a fresh temporary directory; Start() returns once health
// answers SERVING (polled, no fixed sleeps). The destructor kills a server still running.
#pragma once

#include <grpcpp/grpcpp.h>
#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include "tests/support/run_trowel.h"

namespace trowel::testing {

class ServeProcess {
 public:
  // `trowel serve --socket <socket> <extra...>`; stdout and stderr go to files next to it.
  ServeProcess(const std::string& socket, const std::vector<std::string>& extra = {});
  ~ServeProcess();
  ServeProcess(const ServeProcess&) = delete;
  ServeProcess& operator=(const ServeProcess&) = delete;

  // Waits until health reports SERVING; false if the process exited or timeout_s passed.
  bool WaitServing(double timeout_s = 20.0);
  void Signal(int signal_number) const;
  // Waits for the process to end: its exit status, -1 if a signal ended it, -2 on timeout.
  int WaitExit(double timeout_s);
  bool running();
  std::string Stdout() const;
  std::string Stderr() const;
  const std::string& socket() const { return socket_; }
  pid_t pid() const { return pid_; }

 private:
  std::string socket_, out_path_, err_path_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

// RunProgram (tests/support/run_trowel.h) runs any program; its result under the old name.
using ProgramResult = RunResult;

// A channel to unix:<socket> that takes responses of any size.
std::shared_ptr<grpc::Channel> Connect(const std::string& socket);

// One request on a method by its full name ("/pkg.Service/Method"), serialized bytes in and
// out, for services without stubs here. Returns the status; responses in *responses.
grpc::Status RawCall(const std::shared_ptr<grpc::Channel>& channel, const std::string& method,
                     const std::string& request, double timeout_s,
                     std::vector<std::string>* responses);

// grpc.health.v1.Health/Check for the server as a whole: 1 = SERVING, 2 = NOT_SERVING, -1 when
// the call failed.
int HealthStatus(const std::shared_ptr<grpc::Channel>& channel, double timeout_s = 1.0);

}  // namespace trowel::testing
