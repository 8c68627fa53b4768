#pragma once
// A real file in a fresh temporary directory, removed when the object goes away.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace qservo::test {

class TempFile {
 public:
  explicit TempFile(const std::string& contents, const std::string& name = "file.yaml") {
    std::string tmpl = (std::filesystem::temp_directory_path() / "qservo-test-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    path_ = dir_ + "/" + name;
    std::ofstream(path_) << contents;
  }
  ~TempFile() { std::filesystem::remove_all(dir_); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::string path_;
};

}  // namespace qservo::test
