// A fresh temporary directory for a test's output files, removed with its contents on scope exit.
#pragma once

#include <string>
#include <vector>

namespace trowel::testing {

class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  // path()/name
  std::string File(const std::string& name) const;
  // Writes a file in the directory and returns its path.
  std::string Write(const std::string& name, const std::string& contents) const;
  // Names of the files now in the directory, sorted.
  std::vector<std::string> Entries() const;

 private:
  std::string path_;
};

bool FileExists(const std::string& path);
std::string ReadFile(const std::string& path);

}  // namespace trowel::testing
