#include "tests/server/serve_process.h"

#include <fcntl.h>
#include <grpcpp/generic/generic_stub.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

extern char** environ;

namespace trowel::testing {
namespace {

using Clock = std::chrono::steady_clock;

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

ServeProcess::ServeProcess(const std::string& socket, const std::vector<std::string>& extra)
    : socket_(socket), out_path_(socket + ".out"), err_path_(socket + ".err") {
  const int out_fd = ::open(out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  const int err_fd = ::open(err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_fd, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> args = {TROWEL_BINARY, "serve", "--socket", socket};
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_fd);
  ::close(err_fd);
}

ServeProcess::~ServeProcess() {
  if (running()) {
    Signal(SIGKILL);
    WaitExit(10.0);
  }
  ::unlink(out_path_.c_str());
  ::unlink(err_path_.c_str());
}

bool ServeProcess::running() {
  if (pid_ <= 0 || reaped_) return false;
  const pid_t r = ::waitpid(pid_, &status_, WNOHANG);
  if (r == pid_) reaped_ = true;
  return !reaped_;
}

bool ServeProcess::WaitServing(double timeout_s) {
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (Clock::now() < until) {
    if (!running()) return false;
    if (::access(socket_.c_str(), F_OK) == 0 && HealthStatus(Connect(socket_), 0.5) == 1)
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

void ServeProcess::Signal(int signal_number) const {
  if (pid_ > 0 && !reaped_) ::kill(pid_, signal_number);
}

int ServeProcess::WaitExit(double timeout_s) {
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (running()) {
    if (Clock::now() > until) return -2;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (pid_ <= 0) return -2;
  return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
}

std::string ServeProcess::Stdout() const { return Slurp(out_path_); }
std::string ServeProcess::Stderr() const { return Slurp(err_path_); }

std::shared_ptr<grpc::Channel> Connect(const std::string& socket) {
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(-1);
  arguments.SetMaxSendMessageSize(-1);
  return grpc::CreateCustomChannel("unix:" + socket, grpc::InsecureChannelCredentials(), arguments);
}

grpc::Status RawCall(const std::shared_ptr<grpc::Channel>& channel, const std::string& method,
                     const std::string& request, double timeout_s,
                     std::vector<std::string>* responses) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::duration_cast<std::chrono::system_clock::duration>(
                           std::chrono::duration<double>(timeout_s)));
  grpc::CompletionQueue cq;
  auto call = stub.PrepareCall(&context, method, &cq);
  // One operation at a time, each waited for: a blocking call made of async steps.
  auto wait = [&cq]() {
    void* tag = nullptr;
    bool ok = false;
    cq.Next(&tag, &ok);
    return ok;
  };
  int tag = 0;
  call->StartCall(&tag);
  bool ok = wait();
  if (ok) {
    grpc::Slice slice(request);
    grpc::ByteBuffer buffer(&slice, 1);
    call->Write(buffer, &tag);
    ok = wait();
  }
  if (ok) {
    call->WritesDone(&tag);
    ok = wait();
  }
  while (ok) {
    grpc::ByteBuffer buffer;
    call->Read(&buffer, &tag);
    if (!wait()) break;
    std::vector<grpc::Slice> slices;
    (void)buffer.Dump(&slices);
    std::string bytes;
    for (const grpc::Slice& s : slices)
      bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
    if (responses) responses->push_back(bytes);
  }
  grpc::Status status;
  call->Finish(&status, &tag);
  wait();
  cq.Shutdown();
  void* drained = nullptr;
  bool drained_ok = false;
  while (cq.Next(&drained, &drained_ok)) {
  }
  return status;
}

int HealthStatus(const std::shared_ptr<grpc::Channel>& channel, double timeout_s) {
  std::vector<std::string> responses;
  // HealthCheckRequest{service: ""} is the empty message.
  const grpc::Status status =
      RawCall(channel, "/grpc.health.v1.Health/Check", "", timeout_s, &responses);
  if (!status.ok() || responses.size() != 1) return -1;
  // HealthCheckResponse{status}: field 1, varint; an absent field is 0 (UNKNOWN).
  const std::string& r = responses[0];
  if (r.empty()) return 0;
  if (r.size() == 2 && r[0] == 0x08) return r[1];
  return -1;
}

}  // namespace trowel::testing
