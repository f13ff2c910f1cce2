// libFuzzer target: the site reader (coverage/site.h) on arbitrary bytes.
//
// The reader must answer every input with a site or a one-line error, never crash or hang
// (libFuzzer's -timeout catches a hang). What it accepts must be what ValidateSite accepts, with
// rings stored outer counter-clockwise and holes clockwise, as site.h promises; a broken promise
// aborts, so the fuzzer reports it like a crash.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "coverage/site.h"

namespace {

using trowel::coverage::Ring;

void Require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "site reader broke its promise: %s\n", what);
  std::abort();
}

void RequireOriented(const Ring& ring, bool counter_clockwise) {
  const double area = trowel::coverage::SignedArea(ring);
  Require(counter_clockwise ? area > 0.0 : area < 0.0, "ring orientation");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto site = trowel::coverage::ReadSite(text, &error);
  if (!site) {
    Require(!error.empty(), "a rejected site has a message");
    Require(error.find('\n') == std::string::npos, "the message is one line");
    return 0;
  }
  std::string again;
  Require(trowel::coverage::ValidateSite(*site, &again), "a site read is a valid site");
  RequireOriented(site->pour.outer, true);
  for (const Ring& hole : site->pour.holes) RequireOriented(hole, false);
  return 0;
}
