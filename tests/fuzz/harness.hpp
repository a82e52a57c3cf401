// The fuzz harnesses: one entry function per input format, called by the
// libFuzzer executables (scripts/fuzz.sh) and by the corpus replay test.
//
// Each one feeds the input to the host's own reader, as the host would, and
// returns 0. The errors the host reports to its user (crvios::InputError,
// crvios::PluginError) are the expected outcome of a bad input and are
// swallowed; anything else (another exception, a crash, a sanitizer report)
// escapes and is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace crvios::fuzz {

using Entry = int (*)(const uint8_t* data, size_t size);

/// Profile text, optionally followed by a NUL byte and "--set" assignments,
/// one a line: parse_profile_text, apply_override, resolved().
int profile(const uint8_t* data, size_t size);
/// First byte picks the file (even: cam<k>/data.csv, odd: imu0/data.csv),
/// the rest is its text.
int euroc_csv(const uint8_t* data, size_t size);
/// A ground-truth ASL csv or a TUM file (format detected as the host does).
int trajectory(const uint8_t* data, size_t size);
/// First byte picks the file (even: camera sensor.yaml, odd: imu0's).
int sensor_yaml(const uint8_t* data, size_t size);
/// A scripted fake plugin: the bytes decide what each call of a fake
/// estimator's and a fake policy's vtable returns (see plugin_abi.cpp).
int plugin_abi(const uint8_t* data, size_t size);

struct Harness {
  std::string name;  ///< also the corpus folder, tests/fuzz/corpus/<name>/
  Entry entry;
};

/// Every harness, in a fixed order.
const std::vector<Harness>& harnesses();

}  // namespace crvios::fuzz
