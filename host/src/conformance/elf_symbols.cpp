#include "crvios/host/conformance/elf_symbols.hpp"

#include <elf.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace crvios::conformance {

namespace {

// Linker-defined markers that some toolchains export; not the plugin's own.
bool linker_marker(const std::string& name) {
  return name == "_init" || name == "_fini" || name == "_edata" || name == "_end" || name == "__bss_start";
}

template <class Ehdr, class Shdr, class Sym>
std::vector<ExportedSymbol> read_symbols(const std::vector<char>& file, const std::string& path) {
  const auto fail = [&](const std::string& why) -> void {
    throw std::runtime_error(path + ": not a readable ELF shared object (" + why + ")");
  };
  // Bounds-checked view of [offset, offset + size) of the file.
  const auto in_file = [&](uint64_t offset, uint64_t size) {
    return offset <= file.size() && size <= file.size() - offset;
  };
  if (!in_file(0, sizeof(Ehdr))) fail("truncated header");
  Ehdr eh;
  std::memcpy(&eh, file.data(), sizeof eh);
  if (eh.e_type != ET_DYN) fail("not ET_DYN");
  if (eh.e_shentsize != sizeof(Shdr)) fail("unexpected section header size");
  if (!in_file(eh.e_shoff, uint64_t(eh.e_shnum) * sizeof(Shdr))) fail("section headers outside the file");
  std::vector<Shdr> sections(eh.e_shnum);
  if (eh.e_shnum > 0) std::memcpy(sections.data(), file.data() + eh.e_shoff, eh.e_shnum * sizeof(Shdr));

  std::vector<ExportedSymbol> out;
  bool found = false;
  for (const Shdr& sh : sections) {
    if (sh.sh_type != SHT_DYNSYM) continue;
    found = true;
    if (sh.sh_entsize != sizeof(Sym) || !in_file(sh.sh_offset, sh.sh_size)) fail(".dynsym outside the file");
    if (sh.sh_link >= sections.size()) fail(".dynsym string table index");
    const Shdr& strtab = sections[sh.sh_link];
    if (!in_file(strtab.sh_offset, strtab.sh_size)) fail(".dynstr outside the file");
    const char* strings = file.data() + strtab.sh_offset;
    const size_t count = sh.sh_size / sizeof(Sym);
    for (size_t i = 1; i < count; ++i) {  // entry 0 is the null symbol
      Sym s;
      std::memcpy(&s, file.data() + sh.sh_offset + i * sizeof(Sym), sizeof s);
      if (s.st_shndx == SHN_UNDEF) continue;
      const unsigned bind = s.st_info >> 4;
      const unsigned type = s.st_info & 0xf;
      const unsigned vis = s.st_other & 0x3;
      if (bind != STB_GLOBAL && bind != STB_WEAK && bind != STB_GNU_UNIQUE) continue;
      if (vis != STV_DEFAULT && vis != STV_PROTECTED) continue;
      if (type == STT_SECTION || type == STT_FILE) continue;
      if (s.st_name >= strtab.sh_size) fail("symbol name outside .dynstr");
      const size_t max_len = strtab.sh_size - s.st_name;
      const std::string name(strings + s.st_name, strnlen(strings + s.st_name, max_len));
      if (name.empty() || linker_marker(name)) continue;
      out.push_back({name, bind != STB_GLOBAL, type == STT_FUNC || type == STT_GNU_IFUNC});
    }
  }
  if (!found) fail("no .dynsym section");
  return out;
}

}  // namespace

std::vector<ExportedSymbol> exported_symbols(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  const std::vector<char> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (file.size() < EI_NIDENT || std::memcmp(file.data(), ELFMAG, SELFMAG) != 0)
    throw std::runtime_error(path + ": not an ELF file");
  if (file[EI_DATA] != ELFDATA2LSB && file[EI_DATA] != ELFDATA2MSB)
    throw std::runtime_error(path + ": unknown ELF byte order");
  const bool native_le = [] {
    const uint16_t one = 1;
    unsigned char b;
    std::memcpy(&b, &one, 1);
    return b == 1;
  }();
  if ((file[EI_DATA] == ELFDATA2LSB) != native_le)
    throw std::runtime_error(path + ": ELF byte order differs from this machine's (cannot be loaded here)");
  if (file[EI_CLASS] == ELFCLASS64) return read_symbols<Elf64_Ehdr, Elf64_Shdr, Elf64_Sym>(file, path);
  if (file[EI_CLASS] == ELFCLASS32) return read_symbols<Elf32_Ehdr, Elf32_Shdr, Elf32_Sym>(file, path);
  throw std::runtime_error(path + ": unknown ELF class");
}

}  // namespace crvios::conformance
