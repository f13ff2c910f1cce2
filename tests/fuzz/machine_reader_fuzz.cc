// libFuzzer target: the machine-profile reader (dynamics/machine.h) on arbitrary bytes.
//
// Every input gets a profile or a one-line error. A profile that was accepted must be valid and
// must survive being written and read again unchanged (a plan embeds its profile, and `trowel
// check` reads it back from there); a broken promise aborts, so the fuzzer reports it.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dynamics/machine.h"

namespace {

void Require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "machine reader broke its promise: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto machine = trowel::dynamics::ParseMachineJson(text, &error);
  if (!machine) {
    Require(!error.empty(), "a rejected profile has a message");
    Require(error.find('\n') == std::string::npos, "the message is one line");
    return 0;
  }
  Require(trowel::dynamics::ValidateMachine(*machine, &error), "a profile read is valid");
  const std::string written = trowel::dynamics::MachineToJson(*machine);
  const auto reread = trowel::dynamics::ParseMachineJson(written, &error);
  Require(reread.has_value(), "a written profile reads back");
  Require(trowel::dynamics::MachineToJson(*reread) == written, "the round trip is exact");
  return 0;
}
