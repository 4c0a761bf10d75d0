// Outputs are written atomically: to a temporary file beside the target, then renamed over it,
// so a reader (or a crash) never sees a half-written file.
#pragma once

#include <filesystem>
#include <functional>
#include <string_view>

namespace silo {

// Writes `content` to `target` atomically; creates the parent directories. Throws on failure.
void write_file_atomically(const std::filesystem::path& target, std::string_view content);

// Calls write(tmp_path) to produce the file at a temporary path, then renames it to `target`.
// If write throws, the temporary file is removed and the exception propagates. For libraries
// that write by path themselves (HDF5).
void produce_file_atomically(const std::filesystem::path& target,
                             const std::function<void(const std::filesystem::path&)>& write);

}  // namespace silo
