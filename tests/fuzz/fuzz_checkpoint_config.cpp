// libFuzzer harness: the configuration header of a DAT checkpoint (the
// "key=value" text DatModel::save() stores and DatModel::load() checks first)
// through config_from_text(). What it accepts must print back to text that
// reads back to the same configuration.
#include <cstddef>
#include <cstdint>
#include <string>

#include "datnav/dat/config.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto config = datnav::dat::config_from_text(text);
  if (!config) {
    if (config.error().message.empty())
      datnav::fuzz::invariant_failed("a refused header has no message");
    return 0;
  }
  if (!datnav::dat::validate_config(*config))
    datnav::fuzz::invariant_failed("config_from_text accepted a configuration that is not valid");
  const std::string printed = datnav::dat::config_to_text(*config);
  auto again = datnav::dat::config_from_text(printed);
  if (!again) datnav::fuzz::invariant_failed("an accepted configuration does not read back");
  if (datnav::dat::config_to_text(*again) != printed)
    datnav::fuzz::invariant_failed("an accepted configuration changes on a round trip");
  return 0;
}
