// wmm_to_geographiclib: convert a NOAA World Magnetic Model coefficient file
// (WMM.COF text format) into the pair of files GeographicLib's MagneticModel
// reads: NAME.wmm (text metadata) and NAME.wmm.cof (binary coefficients).
//
// Usage: wmm_to_geographiclib INPUT.COF OUTDIR NAME
//
// Input format (NOAA):
//   line 1:   EPOCH MODEL-NAME MM/DD/YYYY        e.g. "2025.0 WMM-2025 11/13/2024"
//   then:     n m g h gdot hdot                  one line per (n, m), 1 <= n, 0 <= m <= n
//   end:      a line of 9s (NOAA writes two); anything after it is ignored.
//
// Output format (GeographicLib, see MagneticModel.cpp / SphericalEngine::coeff::readcoeffs):
//   NAME.wmm      "WMMF-2" then "KEY VALUE" lines.
//   NAME.wmm.cof  8-byte ID, then two coefficient sets: the field at the epoch (g, h)
//                 and its rate of change (gdot, hdot).  Each set is int32 N, int32 M,
//                 (M+1)(2N-M+2)/2 float64 cosine coefficients C (m outer, n inner, n from
//                 m to N, so C[0][0] = 0 is included), then M(2N-M+1)/2 float64 sine
//                 coefficients S (m from 1).  Everything little-endian.
//
// Exit status: 0 on success, 2 on bad usage or malformed input, 1 on I/O failure.

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace {

namespace fs = std::filesystem;

constexpr int kExitIo = 1;
constexpr int kExitInput = 2;
constexpr int kMaxDegree = 1000;  // sanity bound; WMM is 12, WMMHR is 133
constexpr std::size_t kIdLength = 8;  // GeographicLib's MagneticModel::idlength_

// A malformed-input error; the message already names the file and line.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An I/O failure (cannot open, cannot write).
struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Header {
  double epoch = 0;
  std::string model_name;    // e.g. "WMM-2025"
  std::string release_date;  // ISO 8601, e.g. "2024-11-13"
};

// Coefficients indexed [n][m], n = 0..N, m = 0..n.  Row n = 0 stays zero.
struct Model {
  Header header;
  int degree = 0;
  std::vector<std::vector<double>> g, h, gdot, hdot;
};

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i])) != 0) ++i;
    std::size_t j = i;
    while (j < line.size() && std::isspace(static_cast<unsigned char>(line[j])) == 0) ++j;
    if (j > i) fields.push_back(line.substr(i, j - i));
    i = j;
  }
  return fields;
}

std::optional<double> parse_double(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || ptr != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int> parse_int(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  int v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

bool is_terminator(std::string_view first_field) {
  return first_field.size() >= 4 &&
         std::all_of(first_field.begin(), first_field.end(), [](char c) { return c == '9'; });
}

// "MM/DD/YYYY" -> "YYYY-MM-DD"; nullopt if it is not a plausible date.
std::optional<std::string> us_date_to_iso(std::string_view s) {
  const auto a = s.find('/');
  const auto b = a == std::string_view::npos ? a : s.find('/', a + 1);
  if (b == std::string_view::npos) return std::nullopt;
  const auto month = parse_int(s.substr(0, a));
  const auto day = parse_int(s.substr(a + 1, b - a - 1));
  const auto year = parse_int(s.substr(b + 1));
  if (!month || !day || !year || *month < 1 || *month > 12 || *day < 1 || *day > 31 ||
      *year < 1900 || *year > 9999)
    return std::nullopt;
  char buf[16];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02d", *year, *month, *day);
  return std::string(buf);
}

std::string where(const std::string& path, int line) {
  return path + ":" + std::to_string(line) + ": ";
}

Model read_cof(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open " + path);

  Model model;
  bool have_header = false;
  int lineno = 0;
  int last_data_line = 0;
  // seen[n][m] = line number that defined (n, m), 0 if not yet seen.
  std::vector<std::vector<int>> seen;
  struct Row {
    int n, m;
    double g, h, gdot, hdot;
  };
  std::vector<Row> rows;

  std::string line;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto f = split_fields(line);
    if (f.empty()) continue;  // blank lines are harmless

    if (!have_header) {
      if (f.size() != 3)
        throw InputError(where(path, lineno) + "expected header \"EPOCH MODEL-NAME MM/DD/YYYY\", got " +
                         std::to_string(f.size()) + " field(s)");
      const auto epoch = parse_double(f[0]);
      if (!epoch || *epoch <= 0)
        throw InputError(where(path, lineno) + "header epoch \"" + std::string(f[0]) +
                         "\" is not a positive number");
      const auto date = us_date_to_iso(f[2]);
      if (!date)
        throw InputError(where(path, lineno) + "header release date \"" + std::string(f[2]) +
                         "\" is not MM/DD/YYYY");
      model.header = Header{*epoch, std::string(f[1]), *date};
      have_header = true;
      continue;
    }

    if (is_terminator(f[0])) break;  // NOAA's 9999... trailer
    if (f.size() != 6)
      throw InputError(where(path, lineno) + "expected 6 fields \"n m g h gdot hdot\", got " +
                       std::to_string(f.size()));
    const auto n = parse_int(f[0]);
    const auto m = parse_int(f[1]);
    if (!n || !m) throw InputError(where(path, lineno) + "degree and order must be integers");
    if (*n < 1 || *n > kMaxDegree || *m < 0 || *m > *n)
      throw InputError(where(path, lineno) + "invalid degree/order n=" + std::to_string(*n) +
                       " m=" + std::to_string(*m) + " (need 1 <= n <= " +
                       std::to_string(kMaxDegree) + ", 0 <= m <= n)");
    double v[4];
    static constexpr const char* kNames[4] = {"g", "h", "gdot", "hdot"};
    for (int k = 0; k < 4; ++k) {
      const auto x = parse_double(f[2 + k]);
      if (!x)
        throw InputError(where(path, lineno) + kNames[k] + " value \"" + std::string(f[2 + k]) +
                         "\" is not a finite number");
      v[k] = *x;
    }
    if (*m == 0 && (v[1] != 0 || v[3] != 0))
      throw InputError(where(path, lineno) + "h and hdot must be 0 for m = 0");
    if (static_cast<int>(seen.size()) <= *n) seen.resize(*n + 1);
    auto& row = seen[*n];
    if (static_cast<int>(row.size()) <= *m) row.resize(*n + 1, 0);
    if (row[*m] != 0)
      throw InputError(where(path, lineno) + "duplicate coefficient n=" + std::to_string(*n) +
                       " m=" + std::to_string(*m) + " (first given on line " +
                       std::to_string(row[*m]) + ")");
    row[*m] = lineno;
    rows.push_back({*n, *m, v[0], v[1], v[2], v[3]});
    last_data_line = lineno;
  }
  if (in.bad()) throw IoError("error reading " + path);
  if (!have_header) throw InputError(path + ": empty file, no header line");
  if (rows.empty()) throw InputError(where(path, lineno) + "no coefficient lines");
  // A missing 9999 trailer is tolerated: end of file ends the coefficients too.

  const int N = static_cast<int>(seen.size()) - 1;
  for (int n = 1; n <= N; ++n)
    for (int m = 0; m <= n; ++m)
      if (static_cast<int>(seen[n].size()) <= m || seen[n][m] == 0)
        throw InputError(path + ": coefficient n=" + std::to_string(n) + " m=" +
                         std::to_string(m) + " is missing (model has degree " +
                         std::to_string(N) + "; coefficient lines end at line " +
                         std::to_string(last_data_line) + ")");

  model.degree = N;
  auto triangle = [N] {
    std::vector<std::vector<double>> t(N + 1);
    for (int n = 0; n <= N; ++n) t[n].assign(n + 1, 0.0);
    return t;
  };
  model.g = triangle();
  model.h = triangle();
  model.gdot = triangle();
  model.hdot = triangle();
  for (const auto& r : rows) {
    model.g[r.n][r.m] = r.g;
    model.h[r.n][r.m] = r.h;
    model.gdot[r.n][r.m] = r.gdot;
    model.hdot[r.n][r.m] = r.hdot;
  }
  return model;
}

// Shortest text that reads back as the same double ("2025", "2025.5").
std::string number(double x) {
  char buf[64];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, x);
  if (ec != std::errc{}) throw std::logic_error("to_chars failed");
  return std::string(buf, ptr);
}

// "WMM-2025" -> "World Magnetic Model 2025"; other names are used as they are.
std::string describe(const std::string& model_name) {
  if (model_name.size() > 4 && model_name.compare(0, 4, "WMM-") == 0)
    return "World Magnetic Model " + model_name.substr(4);
  return model_name;
}

// 8-character ID: the model name's letters and digits, upper-cased, cut or padded
// to 7, then the revision letter "A" (GeographicLib's own files use e.g. WMM2020A).
std::string make_id(const std::string& model_name) {
  std::string id;
  for (char c : model_name)
    if (std::isalnum(static_cast<unsigned char>(c)) != 0)
      id += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  id.resize(kIdLength - 1, '-');
  id += 'A';
  return id;
}

// Today's UTC date, or that of SOURCE_DATE_EPOCH for reproducible builds.
std::string conversion_date() {
  std::time_t t = std::time(nullptr);
  if (const char* sde = std::getenv("SOURCE_DATE_EPOCH"); sde != nullptr && *sde != '\0') {
    long long v = 0;
    auto [ptr, ec] = std::from_chars(sde, sde + std::char_traits<char>::length(sde), v);
    if (ec == std::errc{} && *ptr == '\0') t = static_cast<std::time_t>(v);
  }
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[16];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm);
  return buf;
}

std::string metadata(const Model& model, const std::string& name, const std::string& input,
                     const std::string& id) {
  const Header& hd = model.header;
  constexpr double kDeltaEpoch = 5;  // WMM is a five-year model
  std::ostringstream o;
  auto kv = [&o](std::string_view key, const std::string& value) {
    o << key << std::string(key.size() < 16 ? 16 - key.size() : 1, ' ') << value << '\n';
  };
  o << "WMMF-2\n";
  o << "# Generated by wmm_to_geographiclib from " << fs::path(input).filename().string()
    << " (" << hd.model_name << ", degree " << model.degree << ").\n";
  o << "# Coefficients are in the file named by appending \".cof\" to this file's name.\n";
  kv("Name", name);
  kv("Description", describe(hd.model_name));
  kv("URL", "https://www.ncei.noaa.gov/products/world-magnetic-model");
  kv("Publisher", "National Oceanic and Atmospheric Administration");
  kv("ReleaseDate", hd.release_date);
  kv("ConversionDate", conversion_date());
  kv("DataVersion", "1");
  kv("Radius", "6371200");
  kv("NumModels", "1");
  kv("Epoch", number(hd.epoch));
  kv("DeltaEpoch", number(kDeltaEpoch));
  kv("MinTime", number(hd.epoch));
  kv("MaxTime", number(hd.epoch + kDeltaEpoch));
  kv("MinHeight", "-1000");
  kv("MaxHeight", "850000");
  kv("Normalization", "SCHMIDT");
  kv("ByteOrder", "little");
  kv("Type", "linear");
  kv("ID", id);
  return o.str();
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xffu);
}

void put_i32(std::string& out, std::int32_t v) { put_u32(out, static_cast<std::uint32_t>(v)); }

void put_f64(std::string& out, double x) {
  static_assert(sizeof(double) == 8 && std::numeric_limits<double>::is_iec559);
  const auto v = std::bit_cast<std::uint64_t>(x);
  for (int i = 0; i < 8; ++i) out += static_cast<char>((v >> (8 * i)) & 0xffu);
}

// One coefficient set in SphericalEngine::coeff layout, N = M = degree.
void put_set(std::string& out, int N, const std::vector<std::vector<double>>& c,
             const std::vector<std::vector<double>>& s) {
  const int M = N;
  put_i32(out, N);
  put_i32(out, M);
  for (int m = 0; m <= M; ++m)
    for (int n = m; n <= N; ++n) put_f64(out, c[n][m]);
  for (int m = 1; m <= M; ++m)
    for (int n = m; n <= N; ++n) put_f64(out, s[n][m]);
}

std::string coefficients(const Model& model, const std::string& id) {
  std::string out = id;
  put_set(out, model.degree, model.g, model.h);
  put_set(out, model.degree, model.gdot, model.hdot);
  return out;
}

// Write via a temporary file and rename, so a failed run leaves no half file behind.
void write_file(const fs::path& path, const std::string& bytes) {
  fs::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot create " + tmp.string());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError("cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw IoError("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
}

bool valid_name(const std::string& name) {
  return !name.empty() && name.find('/') == std::string::npos && name != "." && name != "..";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: " << (argc > 0 ? argv[0] : "wmm_to_geographiclib")
              << " INPUT.COF OUTDIR NAME\n"
                 "  writes OUTDIR/NAME.wmm and OUTDIR/NAME.wmm.cof for GeographicLib\n";
    return kExitInput;
  }
  const std::string input = argv[1];
  const fs::path outdir = argv[2];
  const std::string name = argv[3];
  if (!valid_name(name)) {
    std::cerr << "wmm_to_geographiclib: invalid model NAME \"" << name << "\"\n";
    return kExitInput;
  }
  try {
    const Model model = read_cof(input);
    const std::string id = make_id(model.header.model_name);
    std::error_code ec;
    fs::create_directories(outdir, ec);
    if (ec) throw IoError("cannot create directory " + outdir.string() + ": " + ec.message());
    const fs::path wmm = outdir / (name + ".wmm");
    fs::path cof = wmm;
    cof += ".cof";
    write_file(cof, coefficients(model, id));
    write_file(wmm, metadata(model, name, input, id));
    return 0;
  } catch (const InputError& e) {
    std::cerr << "wmm_to_geographiclib: " << e.what() << '\n';
    return kExitInput;
  } catch (const IoError& e) {
    std::cerr << "wmm_to_geographiclib: " << e.what() << '\n';
    return kExitIo;
  } catch (const std::exception& e) {
    std::cerr << "wmm_to_geographiclib: " << e.what() << '\n';
    return kExitIo;
  }
}
