#include "libraries/dbc_reader/dbc_reader.hpp"

#include <cmath>
#include <sstream>

#include "libraries/bounded_file/bounded_file.hpp"

namespace strapdown {
namespace {

// Splits a line into tokens: words, quoted strings (kept with their quotes) and the single
// characters : | @ ( ) [ ] , ; that structure SG_ lines.
std::vector<std::string> tokenize(const std::string& line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < line.size()) {
    const char c = line[i];
    if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
    } else if (c == '"') {
      const std::size_t end = line.find('"', i + 1);
      const std::size_t stop = end == std::string::npos ? line.size() : end + 1;
      out.push_back(line.substr(i, stop - i));
      i = stop;
    } else if (std::string_view(":|@()[],;").find(c) != std::string_view::npos) {
      out.emplace_back(1, c);
      ++i;
    } else {
      std::size_t j = i;
      while (j < line.size() && std::string_view(" \t\r\":|@()[],;").find(line[j]) == std::string_view::npos) ++j;
      out.push_back(line.substr(i, j - i));
      i = j;
    }
  }
  return out;
}

bool to_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(out);
}

std::uint32_t dbc_id(double raw) {
  const auto id = static_cast<std::uint32_t>(raw);
  return (id & 0x8000'0000u) ? ((id & 0x1FFF'FFFFu) | kCanExtendedFlag) : id;
}

std::string unquote(const std::string& s) {
  return (s.size() >= 2 && s.front() == '"' && s.back() == '"') ? s.substr(1, s.size() - 2) : s;
}

// SG_ name [M|mN] : start|length@order sign (factor,offset) [min|max] "unit" receivers
bool parse_signal(const std::vector<std::string>& t, DbcSignal& s) {
  std::size_t i = 1;
  if (t.size() < 2) return false;
  s.name = t[i++];
  if (i < t.size() && t[i] != ":") {
    const std::string& m = t[i++];
    if (m == "M") {
      s.mux = can::kMultiplexor;
    } else if (m.size() >= 2 && m[0] == 'm') {
      double v = 0;
      if (!to_number(m.substr(1), v)) return false;
      s.mux = static_cast<int>(v);
    } else {
      return false;
    }
  }
  auto expect = [&](const char* what) { return i < t.size() && t[i++] == what; };
  double start = 0, length = 0, factor = 0, offset = 0, min = 0, max = 0;
  if (!expect(":") || i >= t.size() || !to_number(t[i++], start) || !expect("|") || i >= t.size()) return false;
  // "32@0-": the length, then @, then order digit and sign glued together
  if (!to_number(t[i++], length) || !expect("@") || i >= t.size()) return false;
  const std::string order_sign = t[i++];
  if (order_sign.size() != 2 || (order_sign[0] != '0' && order_sign[0] != '1') ||
      (order_sign[1] != '+' && order_sign[1] != '-')) {
    return false;
  }
  if (!expect("(") || i >= t.size() || !to_number(t[i++], factor) || !expect(",") || i >= t.size() ||
      !to_number(t[i++], offset) || !expect(")")) {
    return false;
  }
  if (!expect("[") || i >= t.size() || !to_number(t[i++], min) || !expect("|") || i >= t.size() ||
      !to_number(t[i++], max) || !expect("]")) {
    return false;
  }
  if (i >= t.size() || t[i].empty() || t[i].front() != '"') return false;
  s.unit = unquote(t[i]);
  if (start < 0 || start > 63 || length < 1 || length > 64 || factor == 0) return false;
  s.layout.start_bit = static_cast<std::uint16_t>(start);
  s.layout.length_bits = static_cast<std::uint8_t>(length);
  s.layout.order = order_sign[0] == '1' ? can::ByteOrder::kLittleEndian : can::ByteOrder::kBigEndian;
  s.layout.type = order_sign[1] == '-' ? can::ValueType::kSigned : can::ValueType::kUnsigned;
  s.layout.factor = factor;
  s.layout.offset = offset;
  s.layout.min = min;
  s.layout.max = max;
  return true;
}

DbcMessage* find_mutable(DbcFile& file, std::uint32_t id) {
  for (DbcMessage& m : file.messages) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

DbcSignal* find_signal(DbcMessage* m, const std::string& name) {
  if (m == nullptr) return nullptr;
  for (DbcSignal& s : m->signals) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

}  // namespace

const DbcSignal* DbcMessage::find(const std::string& signal_name) const {
  for (const DbcSignal& s : signals) {
    if (s.name == signal_name) return &s;
  }
  return nullptr;
}

const DbcMessage* DbcFile::find(std::uint32_t id) const {
  for (const DbcMessage& m : messages) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

std::optional<DbcFile> parse_dbc(const std::string& text, std::string& error) {
  DbcFile file;
  std::istringstream in(text);
  std::string line;
  DbcMessage* current = nullptr;
  int number = 0;
  auto fail = [&](const std::string& what) {
    error = "DBC line " + std::to_string(number) + ": " + what;
    return std::nullopt;
  };
  while (std::getline(in, line)) {
    ++number;
    const std::vector<std::string> t = tokenize(line);
    if (t.empty()) {
      current = nullptr;
      continue;
    }
    const std::string& key = t[0];
    if (t.size() == 1) continue;  // the NS_ list: keywords alone on their lines
    if (key == "BO_") {
      // BO_ id name: dlc transmitter
      double id = 0, dlc = 0;
      if (t.size() < 5 || !to_number(t[1], id) || t[3] != ":" || !to_number(t[4], dlc) || dlc < 0 || dlc > 8) {
        return fail("malformed BO_");
      }
      DbcMessage m;
      m.id = dbc_id(id);
      m.name = t[2];
      m.dlc = static_cast<std::uint8_t>(dlc);
      m.transmitter = t.size() > 5 ? t[5] : "";
      file.messages.push_back(m);
      current = &file.messages.back();
    } else if (key == "SG_") {
      if (current == nullptr) return fail("SG_ outside a BO_");
      DbcSignal s;
      if (!parse_signal(t, s)) return fail("malformed SG_");
      current->signals.push_back(s);
    } else if (key == "SIG_VALTYPE_") {
      // SIG_VALTYPE_ id signal : 1 ;   (1 = IEEE float32, 2 = double, unsupported)
      double id = 0, type = 0;
      if (t.size() < 5 || !to_number(t[1], id) || t[3] != ":" || !to_number(t[4], type)) return fail("malformed SIG_VALTYPE_");
      DbcSignal* s = find_signal(find_mutable(file, dbc_id(id)), t[2]);
      if (s == nullptr) return fail("SIG_VALTYPE_ for an unknown signal");
      if (type == 1) {
        if (s->layout.length_bits != 32) return fail("float signal must be 32 bits");
        s->layout.type = can::ValueType::kFloat32;
      } else if (type != 0) {
        return fail("only SIG_VALTYPE_ 0 and 1 are supported");
      }
    } else if (key == "BA_" && t.size() >= 5 && t[1] == "\"GenMsgCycleTime\"" && t[2] == "BO_") {
      double id = 0, ms = 0;
      if (!to_number(t[3], id) || !to_number(t[4], ms) || ms < 0) return fail("malformed GenMsgCycleTime");
      DbcMessage* m = find_mutable(file, dbc_id(id));
      if (m == nullptr) return fail("GenMsgCycleTime for an unknown message");
      m->cycle_ms = static_cast<std::uint32_t>(ms);
    } else if (key == "CM_" && t.size() >= 4 && (t[1] == "BO_" || t[1] == "SG_")) {
      // CM_ BO_ id "text" ;  /  CM_ SG_ id signal "text" ;  (one line each in our files)
      double id = 0;
      if (!to_number(t[2], id)) return fail("malformed CM_");
      DbcMessage* m = find_mutable(file, dbc_id(id));
      if (m == nullptr) return fail("CM_ for an unknown message");
      if (t[1] == "BO_") {
        m->comment = unquote(t[3]);
      } else {
        DbcSignal* s = t.size() >= 5 ? find_signal(m, t[3]) : nullptr;
        if (s == nullptr) return fail("CM_ for an unknown signal");
        s->comment = unquote(t[4]);
      }
    } else if (key == "VAL_" && t.size() >= 3) {
      double id = 0;
      if (!to_number(t[1], id)) continue;  // VAL_ of environment variables: not ours
      DbcSignal* s = find_signal(find_mutable(file, dbc_id(id)), t[2]);
      if (s == nullptr) return fail("VAL_ for an unknown signal");
      for (std::size_t i = 3; i + 1 < t.size(); i += 2) {
        double v = 0;
        if (!to_number(t[i], v)) break;
        s->values[static_cast<std::int64_t>(v)] = unquote(t[i + 1]);
      }
    }
  }
  // Every line of another kind of text is skipped as "not ours" above, so without this a candump
  // log or random bytes would read as a DBC that decodes nothing.
  if (file.messages.empty()) {
    error = "DBC: no messages (no BO_ line in " + std::to_string(number) + " lines): not a DBC file";
    return std::nullopt;
  }
  for (const DbcMessage& m : file.messages) {
    for (const DbcSignal& s : m.signals) {
      if (!can::signal_fits(s.layout, m.dlc)) {
        error = "DBC: signal " + m.name + "." + s.name + " does not fit in " + std::to_string(m.dlc) + " bytes";
        return std::nullopt;
      }
    }
  }
  return file;
}

std::optional<DbcFile> read_dbc_file(const std::string& path, std::string& error) {
  const std::optional<std::string> text = read_bounded_file(path, kMaxDbcBytes, "DBC file", error);
  if (!text) return std::nullopt;
  std::optional<DbcFile> file = parse_dbc(*text, error);
  if (!file) error = path + ": " + error;
  return file;
}

std::vector<DecodedValue> decode_frame(const DbcMessage& message, const CanFrame& frame) {
  std::vector<DecodedValue> out;
  std::optional<double> mux_value;
  for (const DbcSignal& s : message.signals) {
    if (s.mux == can::kMultiplexor) mux_value = can::decode_signal(s.layout, frame.data.data(), frame.dlc);
  }
  for (const DbcSignal& s : message.signals) {
    if (s.mux >= 0 && (!mux_value || static_cast<int>(*mux_value) != s.mux)) continue;
    const std::optional<double> v = can::decode_signal(s.layout, frame.data.data(), frame.dlc);
    if (v) out.push_back({&s, *v});
  }
  return out;
}

}  // namespace strapdown
