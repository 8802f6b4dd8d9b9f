#include "libraries/deviation_card/deviation_card.hpp"

#include <algorithm>
#include <cairo-pdf.h>
#include <cairo.h>
#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>
#include <vector>

#include "interfaces/frames.hpp"

namespace strapdown {
namespace {

// cairo is opened when a card is drawn, not linked: linked, the dynamic loader maps libcairo and
// the dozen libraries it pulls in (pixman, X11, xcb, freetype, fontconfig, png...) into every
// `strapdown` process, and their relocated and touched pages made up ~1.9 MB of the running
// node's 9.4 MB resident set (issue 13: <= 8 MB), for a command an installer runs once. These
// pointers have the names of the functions they stand for, so the drawing code below reads as
// plain cairo; the names are looked up here before the global declarations in <cairo.h>.
#define STRAPDOWN_CAIRO_FUNCTIONS(X)                                                                    \
  X(cairo_arc) X(cairo_create) X(cairo_destroy) X(cairo_image_surface_create) X(cairo_line_to)         \
  X(cairo_move_to) X(cairo_paint) X(cairo_pdf_surface_create) X(cairo_rectangle) X(cairo_scale)       \
  X(cairo_select_font_face) X(cairo_set_font_size) X(cairo_set_line_width) X(cairo_set_source_rgb)    \
  X(cairo_show_page) X(cairo_show_text) X(cairo_status) X(cairo_status_to_string) X(cairo_stroke)     \
  X(cairo_surface_destroy) X(cairo_surface_finish) X(cairo_surface_status) X(cairo_surface_write_to_png)
#define STRAPDOWN_CAIRO_POINTER(name) decltype(&::name) name = nullptr;
STRAPDOWN_CAIRO_FUNCTIONS(STRAPDOWN_CAIRO_POINTER)
#undef STRAPDOWN_CAIRO_POINTER

// Opens libcairo (Debian's libcairo2, a dependency of the package) once; false and `error` set
// when it or one of its functions is missing.
bool load_cairo(std::string& error) {
  static void* library = nullptr;
  if (library != nullptr) return true;
  void* handle = dlopen("libcairo.so.2", RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    error = std::string("cannot draw the deviation card: ") + (why != nullptr ? why : "libcairo.so.2 not found");
    return false;
  }
  const char* missing = nullptr;
#define STRAPDOWN_CAIRO_LOOKUP(name)                                    \
  name = reinterpret_cast<decltype(&::name)>(dlsym(handle, #name)); \
  if (name == nullptr && missing == nullptr) missing = #name;
  STRAPDOWN_CAIRO_FUNCTIONS(STRAPDOWN_CAIRO_LOOKUP)
#undef STRAPDOWN_CAIRO_LOOKUP
  if (missing != nullptr) {
    error = std::string("cannot draw the deviation card: libcairo.so.2 has no ") + missing;
    dlclose(handle);
    return false;
  }
  library = handle;
  return true;
}
#undef STRAPDOWN_CAIRO_FUNCTIONS

// Residual at a magnetic heading: the measured one when a point is within 1 deg, else linear
// between the neighbouring points round the rose (a card row between two swing headings).
std::pair<double, bool> residual_at(const CompassSwing& swing, const SwingFit& fit, double magnetic_deg) {
  std::vector<std::pair<double, double>> by_heading;
  for (std::size_t i = 0; i < swing.size(); ++i) by_heading.emplace_back(swing.point(i).magnetic_deg, fit.residual_deg[i]);
  if (by_heading.empty()) return {0.0, false};
  std::sort(by_heading.begin(), by_heading.end());
  for (const auto& [h, r] : by_heading) {
    if (std::abs(wrap_180(h - magnetic_deg)) <= 1.0) return {r, true};
  }
  // The first point at or after the heading (round the rose) and the one before it.
  std::size_t after = 0;
  while (after < by_heading.size() && by_heading[after].first < magnetic_deg) ++after;
  const auto& hi = by_heading[after % by_heading.size()];
  const auto& lo = by_heading[(after + by_heading.size() - 1) % by_heading.size()];
  const double span = wrap_360(hi.first - lo.first);
  const double t = span > 0.0 ? wrap_360(magnetic_deg - lo.first) / span : 0.0;
  return {lo.second + t * (hi.second - lo.second), false};
}

struct SurfaceCloser {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextCloser {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};

// Printed with two decimals: a residual that rounds to zero is shown as +0.00, not -0.00.
double shown(double deg) { return std::abs(deg) < 0.005 ? 0.0 : deg; }

constexpr double kWidth_pt = 420.0;   // A5 portrait, points
constexpr double kHeight_pt = 595.0;

void text_at(cairo_t* cr, double x, double y, const char* s) {
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s);
}

}  // namespace

DeviationCard::DeviationCard(const CompassSwing& swing, const SwingFit& fit, std::string title)
    : swing_(swing), fit_(fit), title_(std::move(title)) {
  for (std::size_t i = 0; i < kRows; ++i) {
    Row& r = rows_[i];
    r.for_deg = 30.0 * static_cast<double>(i);
    const auto [residual, measured] = residual_at(swing_, fit_, r.for_deg);
    r.residual_deg = residual;
    r.measured = measured;
    r.steer_deg = wrap_360(r.for_deg + residual);
    // What the node removes there: delta at the heading it indicates, about for + delta.
    r.removed_deg = fit_.coefficients.at_deg(r.for_deg + fit_.coefficients.at_deg(r.for_deg));
  }
}

std::string DeviationCard::text() const {
  const DeviationCoefficients& c = fit_.coefficients;
  std::string out;
  char line[256];
  auto add = [&](const char* s) { out += s; };
  std::snprintf(line, sizeof line, "DEVIATION CARD  %s\n", title_.c_str());
  add(line);
  add("delta = A + B sin(psi) + C cos(psi) + D sin(2 psi) + E cos(2 psi)  (indicated - magnetic, deg)\n");
  std::snprintf(line, sizeof line, "A %+.2f  B %+.2f  C %+.2f  D %+.2f  E %+.2f  (removed by the node)\n", c.a_deg, c.b_deg,
                c.c_deg, c.d_deg, c.e_deg);
  add(line);
  std::snprintf(line, sizeof line,
                "swing: %zu headings; deviation before correction rms %.2f deg; residual after correction rms %.2f deg, "
                "max %.2f deg\n\n",
                fit_.points, fit_.rms_deviation_before_deg, fit_.rms_residual_deg, fit_.max_residual_deg);
  add(line);
  add(" FOR   STEER   residual   removed\n");
  add(" mag   compass   deg        deg\n");
  bool any_interpolated = false;
  for (const Row& r : rows_) {
    any_interpolated = any_interpolated || !r.measured;
    const long steer = std::lround(r.steer_deg) % 360;
    std::snprintf(line, sizeof line, " %03.0f   %03ld     %+5.2f%s    %+5.2f\n", r.for_deg, steer, shown(r.residual_deg),
                  r.measured ? " " : "*", shown(r.removed_deg));
    add(line);
  }
  if (any_interpolated) add("* between swing headings: interpolated from the neighbouring points\n");
  return out;
}

bool DeviationCard::write_png(const std::string& path, std::string& error) const { return write(path, false, error); }
bool DeviationCard::write_pdf(const std::string& path, std::string& error) const { return write(path, true, error); }

bool DeviationCard::write(const std::string& path, bool pdf, std::string& error) const {
  if (!load_cairo(error)) return false;
  const std::string temporary = path + ".tmp";
  constexpr double kPngScale = 2.0;  // 840 x 1190 pixels: legible printed at A5
  std::unique_ptr<cairo_surface_t, SurfaceCloser> surface(
      pdf ? cairo_pdf_surface_create(temporary.c_str(), kWidth_pt, kHeight_pt)
          : cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(kWidth_pt * kPngScale),
                                       static_cast<int>(kHeight_pt * kPngScale)));
  auto fail = [&](const char* what, cairo_status_t status) {
    error = std::string(what) + " '" + path + "': " + cairo_status_to_string(status);
    std::remove(temporary.c_str());
    return false;
  };
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) return fail("cannot create", cairo_surface_status(surface.get()));
  std::unique_ptr<cairo_t, ContextCloser> context(cairo_create(surface.get()));
  cairo_t* cr = context.get();
  if (!pdf) cairo_scale(cr, kPngScale, kPngScale);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_select_font_face(cr, "monospace", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 16);
  text_at(cr, 30, 40, "DEVIATION CARD");
  cairo_select_font_face(cr, "monospace", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 8);
  text_at(cr, 30, 56, title_.c_str());
  char line[200];
  const DeviationCoefficients& c = fit_.coefficients;
  std::snprintf(line, sizeof line, "A %+.2f  B %+.2f  C %+.2f  D %+.2f  E %+.2f deg (removed by the node)", c.a_deg, c.b_deg,
                c.c_deg, c.d_deg, c.e_deg);
  text_at(cr, 30, 70, line);
  std::snprintf(line, sizeof line, "%zu headings: before rms %.2f deg; after rms %.2f, max %.2f deg", fit_.points,
                fit_.rms_deviation_before_deg, fit_.rms_residual_deg, fit_.max_residual_deg);
  text_at(cr, 30, 82, line);

  // The table: FOR / STEER in large type, the residual beside it.
  cairo_set_font_size(cr, 12);
  const double top = 110, row_h = 19, x_for = 60, x_steer = 160, x_res = 270;
  cairo_select_font_face(cr, "monospace", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  text_at(cr, x_for, top, "FOR");
  text_at(cr, x_steer, top, "STEER");
  text_at(cr, x_res, top, "residual");
  cairo_select_font_face(cr, "monospace", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_line_width(cr, 0.6);
  for (std::size_t i = 0; i < kRows; ++i) {
    const Row& r = rows_[i];
    const double y = top + row_h * static_cast<double>(i + 1);
    std::snprintf(line, sizeof line, "%03.0f", r.for_deg);
    text_at(cr, x_for, y, line);
    std::snprintf(line, sizeof line, "%03ld", std::lround(r.steer_deg) % 360);
    text_at(cr, x_steer, y, line);
    std::snprintf(line, sizeof line, "%+5.2f%s", shown(r.residual_deg), r.measured ? "" : "*");
    text_at(cr, x_res, y, line);
    cairo_move_to(cr, 40, y + 5);
    cairo_line_to(cr, kWidth_pt - 40, y + 5);
    cairo_stroke(cr);
  }
  cairo_set_font_size(cr, 8);
  const bool any_interpolated = std::any_of(rows_.begin(), rows_.end(), [](const Row& r) { return !r.measured; });
  if (any_interpolated) text_at(cr, 40, top + row_h * 13 + 2, "* between swing headings: interpolated");

  // The curve: deviation before correction (line) with the swing's points, residual after (dots).
  const double px = 50, py = 400, pw = kWidth_pt - 90, ph = 150;
  double span = 1.0;
  for (std::size_t i = 0; i < swing_.size(); ++i) {
    span = std::max(span, std::abs(wrap_180(swing_.point(i).indicated_deg - swing_.point(i).magnetic_deg)));
  }
  span = std::ceil(span);
  auto x_of = [&](double h) { return px + pw * h / 360.0; };
  auto y_of = [&](double d) { return py + ph / 2 - (ph / 2) * d / span; };
  cairo_rectangle(cr, px, py, pw, ph);
  cairo_stroke(cr);
  cairo_move_to(cr, px, y_of(0));
  cairo_line_to(cr, px + pw, y_of(0));
  cairo_stroke(cr);
  for (int h = 0; h <= 360; h += 90) {
    std::snprintf(line, sizeof line, "%03d", h);
    text_at(cr, x_of(h) - 8, py + ph + 12, line);
  }
  std::snprintf(line, sizeof line, "%+.0f", span);
  text_at(cr, px - 22, py + 4, line);
  std::snprintf(line, sizeof line, "%+.0f", -span);
  text_at(cr, px - 22, py + ph, line);
  text_at(cr, px, py - 16, "deviation (deg) against magnetic heading:");
  text_at(cr, px, py - 6, "line = fitted, o = swing (before), x = residual after correction");
  cairo_set_source_rgb(cr, 0.1, 0.3, 0.8);
  for (int h = 0; h <= 360; h += 2) {
    const double d = c.at_deg(h + c.at_deg(h));  // delta is of the indicated heading, about h + delta
    if (h == 0) cairo_move_to(cr, x_of(h), y_of(d));
    else cairo_line_to(cr, x_of(h), y_of(d));
  }
  cairo_stroke(cr);
  for (std::size_t i = 0; i < swing_.size(); ++i) {
    const SwingPoint& p = swing_.point(i);
    cairo_set_source_rgb(cr, 0.1, 0.3, 0.8);
    cairo_arc(cr, x_of(p.magnetic_deg), y_of(wrap_180(p.indicated_deg - p.magnetic_deg)), 2.5, 0, 2 * M_PI);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.8, 0.1, 0.1);
    const double x = x_of(p.magnetic_deg), y = y_of(fit_.residual_deg[i]);
    cairo_move_to(cr, x - 2.5, y - 2.5);
    cairo_line_to(cr, x + 2.5, y + 2.5);
    cairo_move_to(cr, x - 2.5, y + 2.5);
    cairo_line_to(cr, x + 2.5, y - 2.5);
    cairo_stroke(cr);
  }
  cairo_show_page(cr);
  if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) return fail("cannot draw", cairo_status(cr));
  context.reset();
  if (!pdf) {
    const cairo_status_t s = cairo_surface_write_to_png(surface.get(), temporary.c_str());
    if (s != CAIRO_STATUS_SUCCESS) return fail("cannot write", s);
  }
  cairo_surface_finish(surface.get());
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) return fail("cannot write", cairo_surface_status(surface.get()));
  surface.reset();
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    error = "cannot write '" + path + "': rename failed";
    std::remove(temporary.c_str());
    return false;
  }
  return true;
}

}  // namespace strapdown
