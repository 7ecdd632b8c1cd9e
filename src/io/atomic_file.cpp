// Whole-file reads and all-or-nothing writes (temporary file beside the target, then rename).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "depthnav/error.hpp"
#include "depthnav/io.hpp"

namespace depthnav {

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(path + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open (" + std::strerror(errno) + ")");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw Error(path + ": read error");
  return buffer.str();
}

namespace {

std::string temp_name(const std::string& path, size_t index) {
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(index);
}

void write_one(const std::string& tmp, const OutputFile& file) {
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw Error(file.path + ": cannot write (" + std::strerror(errno) + ")");
  bool ok = true;
  const TextSink sink = [f, &ok](std::string_view chunk) {
    ok = ok && std::fwrite(chunk.data(), 1, chunk.size(), f) == chunk.size();
  };
  try {
    file.produce(sink);
  } catch (...) {
    std::fclose(f);
    throw;
  }
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) throw Error(file.path + ": write failed (" + std::strerror(errno) + ")");
}

}  // namespace

void write_files_atomically(const std::vector<OutputFile>& files) {
  std::vector<std::string> temps;
  auto remove_temps = [&temps] {
    for (const auto& t : temps) std::remove(t.c_str());
  };
  try {
    for (size_t i = 0; i < files.size(); ++i) {
      const std::string& path = files[i].path;
      require(!path.empty(), "output path is empty");
      std::error_code ec;
      require(!std::filesystem::is_directory(path, ec), path + ": is a directory");
      temps.push_back(temp_name(path, i));
      write_one(temps.back(), files[i]);
    }
    for (size_t i = 0; i < files.size(); ++i) {
      if (std::rename(temps[i].c_str(), files[i].path.c_str()) != 0) {
        throw Error(files[i].path + ": cannot rename into place (" + std::strerror(errno) + ")");
      }
    }
  } catch (...) {
    remove_temps();
    throw;
  }
}

void write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<OutputFile> outputs;
  for (const auto& file : files) {
    const std::string* contents = &file.second;
    outputs.push_back({file.first, [contents](const TextSink& sink) { sink(*contents); }});
  }
  write_files_atomically(outputs);
}

}  // namespace depthnav
