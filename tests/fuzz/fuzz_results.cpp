// libFuzzer harness: result files. Each line goes through
// record_from_json_line(); a record read back from its own serialisation
// must serialise to the same line. The whole input also goes through
// read_results() as a result file, and what it accepts through the metrics.
#include <cstddef>
#include <cstdint>
#include <string>

#include "datnav/eval/metrics.h"
#include "datnav/eval/runner.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    auto record = datnav::record_from_json_line(line, "line");
    if (!record) continue;
    const std::string once = datnav::record_to_json_line(*record);
    auto again = datnav::record_from_json_line(once, "serialised");
    if (!again) datnav::fuzz::invariant_failed("a record's own serialisation does not read back");
    if (datnav::record_to_json_line(*again) != once)
      datnav::fuzz::invariant_failed("a record changes when written and read back");
  }
  const std::string file = datnav::fuzz::write_input("results.jsonl", data, size);
  auto records = datnav::read_results({file});
  if (!records) return 0;
  const std::string metrics = datnav::metrics_json(datnav::compute_metrics(*records));
  if (metrics.empty()) datnav::fuzz::invariant_failed("empty metrics");
  return 0;
}
