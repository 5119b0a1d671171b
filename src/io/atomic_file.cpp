#include "rotorsens/io/atomic_file.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <unistd.h>

namespace rotorsens::io {

std::filesystem::path writtenPath(const std::string& target) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // fs::canonical fails on a link to a file not written yet: the dangling link was replaced by
  // the result instead of creating the file it names.
  fs::path resolved = target;
  for (int hop = 0; hop < 40 && fs::is_symlink(resolved, ec); ++hop) {  // 40: the kernel's own limit
    const fs::path next = fs::read_symlink(resolved, ec);
    if (ec) break;
    resolved = next.is_absolute() ? next : resolved.parent_path() / next;
  }
  return resolved;
}

void writeFileAtomically(const std::string& target, const std::string& content) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // Through a symbolic link to the file it names: the rename replaced the link itself with a
  // regular file, and the file it pointed to kept its old content.
  const std::string path = writtenPath(target).string();
  // Never over something that is not a regular file: as root, `-o /dev/null` renamed a regular
  // file over the device node (every later use of /dev/null on the machine wrote to that file).
  const fs::file_status status = fs::status(path, ec);
  if (fs::exists(status) && !fs::is_regular_file(status))
    throw std::runtime_error("'" + target + "' exists and is not a regular file: not replaced");
  const std::string temporary = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write '" + temporary + "'");
    out << content;
    out.flush();
    if (!out) {
      std::remove(temporary.c_str());
      throw std::runtime_error("failed writing '" + temporary + "'");
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw std::runtime_error("cannot move the result into '" + path + "'");
  }
}

}  // namespace rotorsens::io
