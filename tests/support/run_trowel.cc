#include "tests/support/run_trowel.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

extern char** environ;

namespace trowel::testing {
namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

RunResult RunProgram(const std::vector<std::string>& args,
                     const std::vector<std::string>& environment) {
  return RunProgramWithin(-1.0, args, environment);
}

// A negative limit: no limit.
RunResult RunProgramWithin(double limit_s, const std::vector<std::string>& args,
                           const std::vector<std::string>& environment) {
  char out_template[] = "/tmp/trowel_out_XXXXXX";
  char err_template[] = "/tmp/trowel_err_XXXXXX";
  const int out_fd = ::mkstemp(out_template);
  const int err_fd = ::mkstemp(err_template);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_fd, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);

  std::vector<std::string> argv_strings = args;
  std::vector<char*> argv;
  for (std::string& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_strings = environment;
  for (char** e = environ; *e; ++e) env_strings.push_back(*e);
  std::vector<char*> env;
  for (std::string& e : env_strings) env.push_back(e.data());
  env.push_back(nullptr);

  RunResult result;
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), env.data()) == 0) {
    int status = 0;
    if (limit_s < 0.0) {
      ::waitpid(pid, &status, 0);
    } else {
      const auto deadline = std::chrono::steady_clock::now() +
                            std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(limit_s));
      while (::waitpid(pid, &status, WNOHANG) == 0) {
        if (std::chrono::steady_clock::now() > deadline) {
          ::kill(pid, SIGKILL);
          ::waitpid(pid, &status, 0);
          result.timed_out = true;
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_fd);
  ::close(err_fd);
  result.out = Slurp(out_template);
  result.err = Slurp(err_template);
  ::unlink(out_template);
  ::unlink(err_template);
  return result;
}

RunResult RunTrowel(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {TROWEL_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return RunProgram(argv);
}

RunResult RunTrowelWithin(double limit_s, const std::vector<std::string>& args) {
  std::vector<std::string> argv = {TROWEL_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return RunProgramWithin(limit_s * kTimeScale, argv);
}

std::string SourcePath(const std::string& relative) {
  return std::string(TROWEL_SOURCE_DIR) + "/" + relative;
}

int LineCount(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += (c == '\n');
  if (!text.empty() && text.back() != '\n') ++lines;
  return lines;
}

}  // namespace trowel::testing
