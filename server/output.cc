#include "server/output.h"

#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace trowel::cli {

bool EndsWithGz(const std::string& path) {
  return path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
}

std::string Gzipped(const std::string& text) {
  z_stream z{};
  // windowBits 15 + 16: a gzip stream, its header without a name or a time (so the same plan
  // gives the same bytes).
  if (deflateInit2(&z, Z_BEST_COMPRESSION, Z_DEFLATED, 15 + 16, 9, Z_DEFAULT_STRATEGY) != Z_OK)
    throw std::runtime_error("gzip: cannot start the compressor");
  std::string out(deflateBound(&z, static_cast<uLong>(text.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  z.avail_in = static_cast<uInt>(text.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (status != Z_STREAM_END) throw std::runtime_error("gzip: the compressor did not finish");
  return out;
}

std::string Ungzipped(const std::string& bytes, const std::string& source) {
  if (bytes.size() < 2 || static_cast<unsigned char>(bytes[0]) != 0x1f ||
      static_cast<unsigned char>(bytes[1]) != 0x8b)
    return bytes;
  z_stream z{};
  if (inflateInit2(&z, 15 + 16) != Z_OK) throw CommandError(source + ": cannot start gunzip");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = static_cast<uInt>(bytes.size());
  std::string out;
  char chunk[1 << 16];
  int status = Z_OK;
  while (status == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(chunk);
    z.avail_out = sizeof chunk;
    status = inflate(&z, Z_NO_FLUSH);
    out.append(chunk, sizeof chunk - z.avail_out);
    if (status == Z_BUF_ERROR && z.avail_in == 0) break;  // the data ends before the stream
  }
  const bool whole = status == Z_STREAM_END && z.avail_in == 0;
  inflateEnd(&z);
  if (!whole)
    throw CommandError(
        source + ": gzip data that does not decompress whole (" +
        (status == Z_STREAM_END ? "bytes after the stream" : "cut short or corrupt") + ")");
  return out;
}

std::string ReadTextFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw CommandError(path + ": is a folder, not a file");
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

void CheckWritable(const std::vector<std::string>& paths) {
  for (size_t i = 0; i < paths.size(); ++i) {
    const std::string& path = paths[i];
    if (path.empty()) continue;
    // (Two outputs to one file: the second would overwrite the first.)
    for (size_t j = 0; j < i; ++j)
      if (paths[j] == path)
        throw CommandError(path + ": given for two outputs; each output needs a file of its own");
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
      throw CommandError(path + ": is a folder, not a file to write");
    const size_t slash = path.find_last_of('/');
    const std::string folder =
        slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
    if (::stat(folder.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      throw CommandError(path + ": cannot write there: the folder " + folder + " does not exist");
    if (::access(folder.c_str(), W_OK) != 0)
      throw CommandError(path + ": cannot write there: the folder " + folder + " is not writable");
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
