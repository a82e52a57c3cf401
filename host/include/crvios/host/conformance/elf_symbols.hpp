// Reads the dynamic symbol table (.dynsym) of an ELF shared object without
// loading it, to check which symbols a plugin exports.
#pragma once

#include <string>
#include <vector>

namespace crvios::conformance {

struct ExportedSymbol {
  std::string name;
  bool weak = false;    ///< STB_WEAK or STB_GNU_UNIQUE (typical of leaked C++ inline/template symbols)
  bool function = false;
};

/// Symbols defined by the file and visible to other objects (binding global,
/// weak or unique; visibility default or protected). Throws
/// std::runtime_error naming the file for a file that is not a valid ELF
/// shared object; never reads out of bounds on a malformed file.
std::vector<ExportedSymbol> exported_symbols(const std::string& path);

}  // namespace crvios::conformance
