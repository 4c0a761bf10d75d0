#include "compare/io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

namespace silo {
namespace {

std::filesystem::path temporary_beside(const std::filesystem::path& target) {
  auto tmp = target;
  tmp += ".tmp." + std::to_string(::getpid());
  return tmp;
}

void rename_over(const std::filesystem::path& from, const std::filesystem::path& to) {
  if (std::rename(from.c_str(), to.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::filesystem::remove(from);
    throw std::runtime_error("cannot rename " + from.string() + " to " + to.string() + ": " + why);
  }
}

}  // namespace

void produce_file_atomically(const std::filesystem::path& target,
                             const std::function<void(const std::filesystem::path&)>& write) {
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path());
  const auto tmp = temporary_beside(target);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  rename_over(tmp, target);
}

void write_file_atomically(const std::filesystem::path& target, std::string_view content) {
  produce_file_atomically(target, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot open " + tmp.string() + " for writing");
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  });
}

}  // namespace silo
