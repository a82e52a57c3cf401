// Replays the fuzz corpora: every file of corpus/<harness>/ through that
// harness's entry function. Built with the normal compiler, run by ctest
// (label fuzz), so that an input that once crashed the host stays a test.
//
//   fuzz_replay CORPUS_DIR [HARNESS...]
//
// Exit 0 when every input passed, 1 when an input let an unexpected
// exception out (the harnesses swallow the host's expected errors), 2 for a
// bad command line or corpus. A crash kills the process; the handler then
// names the input before the default action (core, ctest failure) goes on.
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "harness.hpp"

namespace fs = std::filesystem;

namespace {

// The input being replayed, for the signal handler (only async-signal-safe
// work there: write(2) of a buffer prepared before the call).
char g_current[4096] = "";

void on_fatal_signal(int signal_number) {
  const char prefix[] = "fuzz_replay: fatal signal while replaying ";
  (void)!write(STDERR_FILENO, prefix, sizeof prefix - 1);
  (void)!write(STDERR_FILENO, g_current, strnlen(g_current, sizeof g_current));
  (void)!write(STDERR_FILENO, "\n", 1);
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

std::vector<uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: fuzz_replay CORPUS_DIR [HARNESS...]\n";
    return 2;
  }
  const fs::path corpus = argv[1];
  const std::vector<std::string> only(argv + 2, argv + argc);
  for (int s : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL}) std::signal(s, on_fatal_signal);

  int failures = 0;
  for (const auto& harness : crvios::fuzz::harnesses()) {
    if (!only.empty() && std::find(only.begin(), only.end(), harness.name) == only.end()) continue;
    const fs::path dir = corpus / harness.name;
    std::vector<fs::path> inputs;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.is_regular_file()) inputs.push_back(entry.path());
    // An empty or missing folder would make the test pass while replaying
    // nothing: a corpus that lost its files is an error.
    if (ec || inputs.empty()) {
      std::cerr << dir.string() << ": no corpus files (expected seeds for harness " << harness.name << ")\n";
      return 2;
    }
    std::sort(inputs.begin(), inputs.end());
    for (const fs::path& input : inputs) {
      const std::string name = input.string();
      std::strncpy(g_current, name.c_str(), sizeof g_current - 1);
      const std::vector<uint8_t> bytes = read_bytes(input);
      try {
        harness.entry(bytes.data(), bytes.size());
      } catch (const std::exception& e) {
        std::cerr << name << ": unexpected exception: " << e.what() << "\n";
        ++failures;
      } catch (...) {
        std::cerr << name << ": unexpected exception of unknown type\n";
        ++failures;
      }
    }
    std::cout << harness.name << ": " << inputs.size() << " inputs replayed\n";
  }
  return failures == 0 ? 0 : 1;
}
