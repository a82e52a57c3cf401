#include "crvios/host/run/fault_injection.hpp"

#include <algorithm>
#include <cstdlib>

#include "crvios/host/error.hpp"

namespace crvios::run {

std::vector<InjectedFault> parse_fault_spec(const std::string& spec) {
  std::vector<InjectedFault> out;
  size_t begin = 0;
  while (begin <= spec.size() && !spec.empty()) {
    const size_t end = std::min(spec.find(',', begin), spec.size());
    const std::string item = spec.substr(begin, end - begin);
    const size_t at = item.find('@');
    const std::string kind = item.substr(0, at);
    const std::string index = at == std::string::npos ? "" : item.substr(at + 1);
    const bool digits = !index.empty() && index.size() <= 18 && index.find_first_not_of("0123456789") == std::string::npos;
    if ((kind != "crash" && kind != "hang") || !digits)
      throw InputError(std::string(kFaultInjectEnv) + "=\"" + spec + "\": item \"" + item +
                       "\": expected crash@N or hang@N with N a frame index, items separated by commas");
    out.push_back({kind == "crash" ? InjectedFault::Kind::Crash : InjectedFault::Kind::Hang,
                   std::strtoull(index.c_str(), nullptr, 10)});
    begin = end + 1;
  }
  return out;
}

std::vector<InjectedFault> faults_from_environment() {
  const char* env = std::getenv(kFaultInjectEnv);
  return env == nullptr ? std::vector<InjectedFault>{} : parse_fault_spec(env);
}

}  // namespace crvios::run
