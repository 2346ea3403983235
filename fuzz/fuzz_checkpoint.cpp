// A tune checkpoint as `tune planner|controller --checkpoint` opens it. Inputs
// whose first byte is odd get the header of the fuzzed job in front, so that
// the records behind it are reached without guessing a 64-bit fingerprint.

#include <cinttypes>

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/tune/checkpoint.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  const std::string job = "fuzz job";
  std::string content = fuzz::text(data, size);
  if (size > 0 && (data[0] & 1u) != 0) {
    char header[96];
    std::snprintf(header, sizeof header, "quadtrack tune checkpoint 1\njob %016" PRIx64 "\n",
                  tune::EvaluationJournal::fingerprint(job));
    content = header + content.substr(1);
  }
  const std::string path = fuzz::scratchFile(content, ".ckpt");
  fuzz::expectContract([&] {
    tune::EvaluationJournal journal(path, job);
    if (journal.size() != journal.loaded()) std::abort();
  });
  return 0;
}
