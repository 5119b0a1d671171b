#pragma once
/// \file atomic_file.hpp
/// Result files appear whole or not at all: written to a temporary beside the target, then renamed.

#include <filesystem>
#include <string>

namespace rotorsens::io {

/// The file a write to `path` lands in: `path` itself, or the file its chain of symbolic links
/// names (followed link by link, a relative link from its own directory, so a link to a file not
/// written yet names that file).
std::filesystem::path writtenPath(const std::string& path);

/// Writes `content` to `path` atomically (through a symbolic link, to the file it names); throws
/// std::runtime_error naming the path on failure, and where `path` exists but is not a regular file
/// (a device such as /dev/null, a FIFO, a socket), which is never replaced.
void writeFileAtomically(const std::string& path, const std::string& content);

}  // namespace rotorsens::io
