// An output file that is either complete or absent: rows go to NAME.tmp through a buffer set up
// at open (so writing allocates nothing), and only commit() flushes, fsyncs and renames it into
// place. Abandoned (error, crash, ^C) it is removed, never left looking complete.
#pragma once

#include <cstdio>
#include <memory>
#include <string>

namespace strapdown {

class OutputFile {
 public:
  OutputFile() = default;
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  bool open(const std::string& path, std::string& error);
  std::FILE* get() { return file_; }
  bool commit(std::string& error);

 private:
  std::string path_;
  std::string tmp_path_;
  std::FILE* file_ = nullptr;
  bool to_stdout_ = false;
  std::unique_ptr<char[]> buffer_;
};

}  // namespace strapdown
