#include "server/output.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace trowel::cli {

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CommandError(path + ": cannot open file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw CommandError(path + ": read error");
  return buffer.str();
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string temporary = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw CommandError(path + ": cannot open file for writing");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      std::remove(temporary.c_str());
      throw CommandError(path + ": write failed");
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw CommandError(path + ": cannot move the written file into place");
  }
}

void CommitAll(const std::vector<PendingFile>& files) {
  std::vector<std::string> written;
  try {
    for (const PendingFile& file : files) {
      WriteFileAtomically(file.path, file.contents);
      written.push_back(file.path);
    }
  } catch (const CommandError&) {
    for (const std::string& path : written) std::remove(path.c_str());
    throw;
  }
}

}  // namespace trowel::cli
