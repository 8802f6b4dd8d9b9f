// An output file that is either complete or absent, and that never replaces or follows what it
// should not:
//   - a regular file (or a new one) is written to an unnamed temporary in the target's folder
//     (O_TMPFILE; where the file system has none, a fresh name made with O_CREAT | O_EXCL, which
//     never follows a link planted there), given a unique name only at publish() and renamed over
//     the target. Abandoned (an error, a signal, a crash) nothing is left: an O_TMPFILE has no name
//     to leave, a named temporary is removed by the destructor. The target's mode (and, for root,
//     its owner) is kept.
//   - a symbolic link as the target is followed to the file it names, and that file is replaced;
//     the link stays a link.
//   - a device, a fifo or a socket is written in place (`--output /dev/null` stays a device).
//   - "-" is standard output: streamed, so a failure cannot take back what was written.
// Rows go through a buffer set up at open, so writing allocates nothing.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <sys/stat.h>

namespace strapdown {

// Whether `input` and `output` (links followed; "-" is standard input for the first, standard
// output for the second) are the same regular file. Special files (a terminal as both stdin and
// stdout, /dev/null) are never "the same": writing them destroys nothing.
bool same_regular_file(const std::string& input, const std::string& output);
// Whether two output paths would land in the same file (existing or not), e.g. --output X --truth X.
bool same_output(const std::string& a, const std::string& b);

class OutputFile {
 public:
  // kUnnamed: O_TMPFILE where the file system has it (else a named one); kNamed: always a named
  // temporary (the fallback, chosen directly by its tests).
  enum class Temporary { kUnnamed, kNamed };
  explicit OutputFile(Temporary temporary = Temporary::kUnnamed) : temporary_(temporary) {}
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  bool open(const std::string& path, std::string& error);
  std::FILE* get() { return file_; }

  // Two steps, so that several outputs are all complete before any of them appears:
  // finish() flushes (and fsyncs a regular file) and reports a write error; publish() gives the
  // finished file its name.
  bool finish(std::string& error);
  bool publish(std::string& error);
  bool commit(std::string& error) { return finish(error) && publish(error); }

  // Standard output or a special file: what was written cannot be taken back.
  bool writes_in_place() const { return kind_ == Kind::kStdout || kind_ == Kind::kInPlace; }
  // The temporary's name while there is one (tests), empty for O_TMPFILE, stdout and in place.
  const std::string& temporary_path() const { return tmp_path_; }

 private:
  enum class Kind { kNone, kStdout, kInPlace, kUnnamedTemporary, kNamedTemporary };
  void abandon();

  Temporary temporary_;
  Kind kind_ = Kind::kNone;
  std::string path_;      // the target, links followed
  std::string folder_;    // its folder
  std::string tmp_path_;  // the named temporary (kNamedTemporary)
  std::FILE* file_ = nullptr;
  bool finished_ = false;
  std::unique_ptr<char[]> buffer_;
};

}  // namespace strapdown
