#include "libraries/calibrator/calibrator.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "interfaces/frames.hpp"
#include "libraries/heading_math/heading_math.hpp"

namespace strapdown {
namespace calibration_fit {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0) {
  char text[256];
  std::snprintf(text, sizeof text, fmt, a, b, c);
  return text;
}

// The node's own tilt formula (heading_math), in degrees for the reject messages.
double pitch_deg(const Vec3& f) { return rad_to_deg(heading_math::tilt_from_specific_force(f).pitch_rad); }
double roll_deg(const Vec3& f) { return rad_to_deg(heading_math::tilt_from_specific_force(f).roll_rad); }

std::size_t cell_of(const Vec3& u) {
  const double z = std::clamp(u.z(), -1.0, 1.0 - 1e-12);
  // Equal-area bands: uniform in z (Archimedes), 12 sectors of azimuth in each.
  const auto band = static_cast<std::size_t>((z + 1.0) * 0.5 * 8.0);
  const double az = std::atan2(u.y(), u.x()) + std::numbers::pi;
  const auto sector = std::min<std::size_t>(11, static_cast<std::size_t>(az / (2.0 * std::numbers::pi) * 12.0));
  return std::min<std::size_t>(7, band) * 12 + sector;
}

// Attitude spread and the flatness of the field cloud: the checks that give a user an action.
void spread(std::span<const HeldSample> s, FitQuality& q) {
  double pmin = 1e9, pmax = -1e9, rmin = 1e9, rmax = -1e9;
  Vec3 mean = Vec3::Zero();
  for (const HeldSample& h : s) {
    pmin = std::min(pmin, pitch_deg(h.acc_g));
    pmax = std::max(pmax, pitch_deg(h.acc_g));
    rmin = std::min(rmin, roll_deg(h.acc_g));
    rmax = std::max(rmax, roll_deg(h.acc_g));
    mean += h.mag_G;
  }
  mean /= static_cast<double>(s.size());
  Mat3 cov = Mat3::Zero();
  for (const HeldSample& h : s) cov += (h.mag_G - mean) * (h.mag_G - mean).transpose();
  const Vec3 ev = Eigen::SelfAdjointEigenSolver<Mat3>(cov).eigenvalues();  // ascending
  q.pitch_span_deg = pmax - pmin;
  q.roll_span_deg = rmax - rmin;
  q.planarity = ev(2) > 0 ? std::sqrt(std::max(0.0, ev(0)) / ev(2)) : 0.0;
}

bool any_non_finite(std::span<const HeldSample> s) {
  return std::any_of(s.begin(), s.end(), [](const HeldSample& h) {
    return !h.mag_G.allFinite() || !h.acc_g.allFinite() || !std::isfinite(h.tilt_pitch_deg) || !std::isfinite(h.tilt_roll_deg);
  });
}

// The acceptance limit for an rms residual: a perfect fit to noisy data leaves about the noise
// (its radial part); what is above that must be small against the field itself.
double residual_limit_mG(const CalibratorOptions& o, double radius_G) {
  if (o.max_rms_residual_mG > 0.0) return o.max_rms_residual_mG;
  return 3.0 * o.measured_noise_mG + 0.01 * 1000.0 * radius_G;
}

std::string residual_limit_text(const CalibratorOptions& o, double radius_G) {
  if (o.max_rms_residual_mG > 0.0) return format("%.1f mG (--max-rms-mG)", o.max_rms_residual_mG);
  return format("%.1f mG (3 x the measured noise %.1f mG + 1 %% of the %.0f mG field)", residual_limit_mG(o, radius_G),
                o.measured_noise_mG, 1000.0 * radius_G);
}

FitResult reject(FitResult r, FitRejection why, std::string reason) {
  r.accepted = false;
  r.rejection = why;
  r.reason = std::move(reason);
  return r;
}

// W (symmetric) from its 6 parameters: diagonal, then (0,1), (0,2), (1,2).
Mat3 sym(const Eigen::Matrix<double, 6, 1>& w) {
  Mat3 m;
  m << w(0), w(3), w(4), w(3), w(1), w(5), w(4), w(5), w(2);
  return m;
}

double cost(std::span<const HeldSample> s, const Vec3& c, const Mat3& w, double radius) {
  double sum = 0;
  for (const HeldSample& h : s) {
    const double r = (w * (h.mag_G - c)).norm() - radius;
    sum += r * r;
  }
  return sum;
}

FitResult fit_ellipsoid(std::span<const HeldSample> s, const CalibratorOptions& o, FitResult r) {
  FitQuality& q = r.quality;
  if (s.size() < kMinEllipsoidSamples) {
    return reject(r, FitRejection::kTooFewSamples, format("too few samples (%.0f < %.0f): keep turning the unit through more orientations",
                            static_cast<double>(s.size()), static_cast<double>(kMinEllipsoidSamples)));
  }
  spread(s, q);
  if (q.planarity < 0.1) {
    return reject(r, FitRejection::kLowCoverage, "all samples in one plane: ellipsoid needs tilt; use --method planar or tumble the unit");
  }
  if (q.pitch_span_deg < 30.0) {
    return reject(r, FitRejection::kLowCoverage, format("too little coverage in pitch (%.0f deg): tilt the nose up and down", q.pitch_span_deg));
  }
  if (q.roll_span_deg < 30.0) {
    return reject(r, FitRejection::kLowCoverage, format("too little coverage in roll (%.0f deg): roll the unit left and right", q.roll_span_deg));
  }
  // Algebraic fit about the mean (conditioning): a x^2 + b y^2 + c z^2 + 2f yz + 2g xz + 2h xy
  // + 2p x + 2q y + 2r z = 1, linear least squares via the 9x9 normal equations.
  Vec3 mean = Vec3::Zero();
  for (const HeldSample& h : s) mean += h.mag_G;
  mean /= static_cast<double>(s.size());
  Eigen::Matrix<double, 9, 9> ata = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 1> atb = Eigen::Matrix<double, 9, 1>::Zero();
  for (const HeldSample& h : s) {
    const Vec3 d = h.mag_G - mean;
    Eigen::Matrix<double, 9, 1> row;
    row << d.x() * d.x(), d.y() * d.y(), d.z() * d.z(), 2 * d.y() * d.z(), 2 * d.x() * d.z(), 2 * d.x() * d.y(),
        2 * d.x(), 2 * d.y(), 2 * d.z();
    ata.selfadjointView<Eigen::Lower>().rankUpdate(row);
    atb += row;
  }
  ata = ata.selfadjointView<Eigen::Lower>();
  const Eigen::Matrix<double, 9, 1> v = ata.ldlt().solve(atb);
  Mat3 a;
  a << v(0), v(5), v(4), v(5), v(1), v(3), v(4), v(3), v(2);
  const Vec3 lin(v(6), v(7), v(8));
  const Vec3 centre_rel = -a.ldlt().solve(lin);
  const double k = 1.0 + centre_rel.dot(a * centre_rel);
  if (!v.allFinite() || !(k > 0.0)) return reject(r, FitRejection::kImplausible, "the samples do not describe an ellipsoid: repeat the tumble away from steel");
  const Mat3 m = a / k;
  Eigen::SelfAdjointEigenSolver<Mat3> eig(m);
  if (eig.eigenvalues().minCoeff() <= 0.0) {
    return reject(r, FitRejection::kImplausible, "the samples do not describe an ellipsoid: repeat the tumble away from steel");
  }
  const Mat3 sqrt_m = eig.operatorSqrt();
  q.fitted_radius_G = std::pow(m.determinant(), -1.0 / 6.0);  // geometric-mean radius of the raw data
  q.expected_field_G = o.expected_field_G;
  const double radius = o.expected_field_G > 0.0 ? o.expected_field_G : q.fitted_radius_G;
  Vec3 c = centre_rel + mean;
  Mat3 w = radius * sqrt_m;

  // Levenberg-Marquardt on r_i = |W (m_i - c)| - R, parameters (c, 6 of W).
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  Eigen::Matrix<double, 6, 1> wp;
  wp << w(0, 0), w(1, 1), w(2, 2), w(0, 1), w(0, 2), w(1, 2);
  double f = cost(s, c, w, radius);
  double lambda = 1e-3;
  int it = 0;
  bool converged = false;
  for (; it < 50 && !converged; ++it) {
    Mat9 jtj = Mat9::Zero();
    Vec9 jtr = Vec9::Zero();
    for (const HeldSample& h : s) {
      const Vec3 d = h.mag_G - c;
      const Vec3 u = w * d;
      const double n = u.norm();
      if (n <= 0.0) continue;
      Vec9 j;
      j.head<3>() = -(w.transpose() * u) / n;  // W symmetric: d|Wd|/dc = -W^T u / |u|
      j(3) = u(0) * d(0) / n;
      j(4) = u(1) * d(1) / n;
      j(5) = u(2) * d(2) / n;
      j(6) = (u(0) * d(1) + u(1) * d(0)) / n;
      j(7) = (u(0) * d(2) + u(2) * d(0)) / n;
      j(8) = (u(1) * d(2) + u(2) * d(1)) / n;
      jtj.selfadjointView<Eigen::Lower>().rankUpdate(j);
      jtr += j * (n - radius);
    }
    jtj = jtj.selfadjointView<Eigen::Lower>();
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Mat9 damped = jtj;
      damped.diagonal() *= (1.0 + lambda);
      const Vec9 step = -damped.ldlt().solve(jtr);
      const Vec3 c_new = c + step.head<3>();
      const Eigen::Matrix<double, 6, 1> wp_new = wp + step.tail<6>();
      const double f_new = cost(s, c_new, sym(wp_new), radius);
      if (std::isfinite(f_new) && f_new <= f) {
        const double gain = f - f_new;
        c = c_new;
        wp = wp_new;
        w = sym(wp);
        f = f_new;
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
        // Converged when a step no longer changes the cost measurably.
        if (gain <= 1e-9 * (f + gain) || step.norm() < 1e-12) converged = true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  q.iterations = it;
  q.sample_count = s.size();
  q.radius_G = radius;
  q.rms_residual_mG = 1000.0 * std::sqrt(f / static_cast<double>(s.size()));
  q.noise_mG = o.measured_noise_mG;
  q.residual_limit_mG = residual_limit_mG(o, radius);
  // W maps the raw field onto the sphere of the Earth field's radius: it is the soft-iron table.
  const Mat3 soft = w;
  const Vec3 ev = Eigen::SelfAdjointEigenSolver<Mat3>(soft).eigenvalues();
  q.eigen_min = ev.minCoeff();
  q.eigen_max = ev.maxCoeff();
  q.condition = q.eigen_min > 0 ? q.eigen_max / q.eigen_min : INFINITY;
  std::array<Vec3, Calibrator::kCapacity> dirs;
  const std::size_t nd = std::min(s.size(), dirs.size());
  for (std::size_t i = 0; i < nd; ++i) dirs[i] = (soft * (s[i].mag_G - c)).normalized();
  q.coverage_pct = sphere_coverage_pct({dirs.data(), nd});

  CalibrationRecord& rec = r.record;
  rec.table.hard_iron_G = c;
  rec.table.soft_iron = soft;
  rec.method = CalibrationMethod::kEllipsoid;
  rec.sample_count = static_cast<std::uint32_t>(s.size());
  rec.rms_residual_mG = q.rms_residual_mG;
  rec.coverage_pct = q.coverage_pct;
  rec.field_G = radius;

  if (!c.allFinite() || !soft.allFinite()) return reject(r, FitRejection::kImplausible, "the fit did not converge: repeat the tumble away from steel");
  if (q.fitted_radius_G < 0.15 || q.fitted_radius_G > 0.95) {
    return reject(r, FitRejection::kImplausible, format("fitted field %.0f mG is not an Earth field (150..950 mG): move away from magnets and steel",
                            1000.0 * q.fitted_radius_G));
  }
  if (o.expected_field_G > 0.0 && std::abs(q.fitted_radius_G / o.expected_field_G - 1.0) > 0.2) {
    return reject(r, FitRejection::kImplausible, format("fitted field %.0f mG but %.0f mG expected here: check --expected-field-G, or a magnetic "
                            "disturbance is near", 1000.0 * q.fitted_radius_G, 1000.0 * o.expected_field_G));
  }
  if (c.cwiseAbs().maxCoeff() > 1.0) {
    return reject(r, FitRejection::kImplausible, format("hard iron %.0f mG on an axis: a magnet or magnetised part is too near the sensor",
                            1000.0 * c.cwiseAbs().maxCoeff()));
  }
  if (q.eigen_min < 0.5 || q.eigen_max > 2.0 || q.condition > 2.5) {
    return reject(r, FitRejection::kImplausible, format("soft-iron correction implausible (eigenvalues %.2f..%.2f): soft iron too near the sensor; "
                            "relocate it or remove the steel", q.eigen_min, q.eigen_max));
  }
  if (q.coverage_pct < 25.0) {
    return reject(r, FitRejection::kLowCoverage, format("too little coverage (%.0f %% of orientations): turn the unit through more headings, "
                            "pitch and roll", q.coverage_pct));
  }
  if (q.rms_residual_mG > q.residual_limit_mG) {
    return reject(r, FitRejection::kHighResidual, format("residual %.1f mG above ", q.rms_residual_mG) + residual_limit_text(o, radius) +
                         ": a magnetic disturbance moved with the unit, or it was near steel; repeat away from vehicles "
                         "and buildings");
  }
  r.accepted = true;
  return r;
}

// The note's planar method, from a level swing.
FitResult fit_planar(std::span<const HeldSample> s, const CalibratorOptions& o, FitResult r) {
  FitQuality& q = r.quality;
  if (s.size() < kMinPlanarSamples) {
    return reject(r, FitRejection::kTooFewSamples, format("too few samples (%.0f < %.0f): swing the unit through a full circle",
                            static_cast<double>(s.size()), static_cast<double>(kMinPlanarSamples)));
  }
  spread(s, q);
  double max_tilt = 0;
  for (const HeldSample& h : s) max_tilt = std::max({max_tilt, std::abs(pitch_deg(h.acc_g)), std::abs(roll_deg(h.acc_g))});
  if (max_tilt > 10.0) {
    return reject(r, FitRejection::kImplausible, format("the planar method needs a level swing (tilt up to %.0f deg): swing the unit level, or use "
                            "--method ellipsoid", max_tilt));
  }
  // Conic a x^2 + b xy + c y^2 + d x + e y = 1 about the mean.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const HeldSample& h : s) mean += h.mag_G.head<2>();
  mean /= static_cast<double>(s.size());
  Eigen::Matrix<double, 5, 5> ata = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 5, 1> atb = Eigen::Matrix<double, 5, 1>::Zero();
  for (const HeldSample& h : s) {
    const Eigen::Vector2d p = h.mag_G.head<2>() - mean;
    Eigen::Matrix<double, 5, 1> row;
    row << p.x() * p.x(), p.x() * p.y(), p.y() * p.y(), p.x(), p.y();
    ata += row * row.transpose();
    atb += row;
  }
  const Eigen::Matrix<double, 5, 1> v = ata.ldlt().solve(atb);
  Eigen::Matrix2d a;
  a << v(0), v(1) / 2, v(1) / 2, v(2);
  const Eigen::Vector2d centre_rel = -0.5 * a.ldlt().solve(Eigen::Vector2d(v(3), v(4)));
  const double k = 1.0 + centre_rel.dot(a * centre_rel);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(a / k);
  if (!v.allFinite() || !(k > 0) || eig.eigenvalues().minCoeff() <= 0.0) {
    return reject(r, FitRejection::kImplausible, "the swing does not trace an ellipse: swing through a full circle away from steel");
  }
  const Eigen::Vector2d centre = centre_rel + mean;
  const double major = 1.0 / std::sqrt(eig.eigenvalues()(0));  // smallest eigenvalue: longest axis
  const double minor = 1.0 / std::sqrt(eig.eigenvalues()(1));
  const Eigen::Vector2d major_dir = eig.eigenvectors().col(0);
  const double alpha = std::atan2(major_dir.y(), major_dir.x());  // 45 deg in the note's figure
  // Rotate the reading so the major axis lies on x, scale it to the minor axis, rotate back.
  const Eigen::Matrix2d rot = Eigen::Rotation2Dd(alpha).toRotationMatrix();
  const Eigen::Matrix2d m2 = rot * Eigen::Vector2d(minor / major, 1.0).asDiagonal() * rot.transpose();

  double sum = 0;
  std::bitset<12> sectors;
  for (const HeldSample& h : s) {
    const Eigen::Vector2d p = m2 * (h.mag_G.head<2>() - centre);
    sum += (p.norm() - minor) * (p.norm() - minor);
    const double az = std::atan2(p.y(), p.x()) + std::numbers::pi;
    sectors.set(std::min<std::size_t>(11, static_cast<std::size_t>(az / (2 * std::numbers::pi) * 12)));
  }
  q.sample_count = s.size();
  q.rms_residual_mG = 1000.0 * std::sqrt(sum / static_cast<double>(s.size()));
  q.fitted_radius_G = q.radius_G = minor;
  q.expected_field_G = o.expected_field_G;
  q.eigen_min = minor / major;
  q.eigen_max = 1.0;
  q.condition = major / minor;
  q.coverage_pct = 100.0 * static_cast<double>(sectors.count()) / 12.0;

  CalibrationRecord& rec = r.record;
  rec.table.hard_iron_G = Vec3(centre.x(), centre.y(), 0.0);  // a level swing cannot see z
  rec.table.soft_iron = Mat3::Identity();
  rec.table.soft_iron.topLeftCorner<2, 2>() = m2;
  rec.method = CalibrationMethod::kPlanar;
  rec.sample_count = static_cast<std::uint32_t>(s.size());
  rec.rms_residual_mG = q.rms_residual_mG;
  rec.coverage_pct = q.coverage_pct;
  rec.field_G = minor;

  if (sectors.count() < 10) {
    return reject(r, FitRejection::kLowCoverage, format("swing through a full circle: only %.0f deg of heading covered", 30.0 * static_cast<double>(sectors.count())));
  }
  if (minor / major < 0.5) {
    return reject(r, FitRejection::kImplausible, format("ellipse axis ratio %.2f: soft iron too strong near the sensor; relocate it", minor / major));
  }
  q.noise_mG = o.measured_noise_mG;
  q.residual_limit_mG = residual_limit_mG(o, minor);
  if (q.rms_residual_mG > q.residual_limit_mG) {
    return reject(r, FitRejection::kHighResidual, format("residual %.1f mG above ", q.rms_residual_mG) + residual_limit_text(o, minor) +
                         ": the swing was not level or steel moved nearby; repeat");
  }
  r.accepted = true;
  return r;
}

FitResult fit_level(std::span<const HeldSample> s, const CalibratorOptions& o, FitResult r) {
  FitQuality& q = r.quality;
  if (s.size() < kMinLevelSamples) {
    return reject(r, FitRejection::kTooFewSamples, format("too few samples (%.0f < %.0f): leave the unit at rest for longer",
                            static_cast<double>(s.size()), static_cast<double>(kMinLevelSamples)));
  }
  Vec3 mean = Vec3::Zero();
  double tilt_p = 0, tilt_r = 0;
  for (const HeldSample& h : s) {
    mean += h.acc_g;
    tilt_p += h.tilt_pitch_deg;
    tilt_r += h.tilt_roll_deg;
  }
  const double n = static_cast<double>(s.size());
  mean /= n;
  tilt_p /= n;
  tilt_r /= n;
  Vec3 var = Vec3::Zero();
  double tilt_var = 0;
  for (const HeldSample& h : s) {
    var += (h.acc_g - mean).cwiseAbs2();
    tilt_var += std::pow(h.tilt_pitch_deg - tilt_p, 2) + std::pow(h.tilt_roll_deg - tilt_r, 2);
  }
  q.sample_count = s.size();
  q.pitch_span_deg = o.two_axis_tilt ? tilt_p : pitch_deg(mean);
  q.roll_span_deg = o.two_axis_tilt ? tilt_r : roll_deg(mean);
  CalibrationRecord& rec = r.record;
  rec.acc_method = CalibrationMethod::kLevel;
  if (o.two_axis_tilt) {
    if (std::sqrt(tilt_var / n) > 0.2) return reject(r, FitRejection::kImplausible, "the unit moved during leveling: keep it still on a level surface");
    if (std::abs(tilt_p) > 5.0 || std::abs(tilt_r) > 5.0) {
      return reject(r, FitRejection::kImplausible, format("tilt %.1f/%.1f deg is too large for a zero offset: is the surface level?", tilt_p, tilt_r));
    }
    rec.table.tilt_zero_pitch_deg = tilt_p;
    rec.table.tilt_zero_roll_deg = tilt_r;
  } else {
    if (std::sqrt(var.maxCoeff()) > 0.01) return reject(r, FitRejection::kImplausible, "the unit moved during leveling: keep it still on a level surface");
    if (std::abs(mean.norm() - 1.0) > 0.05) {
      return reject(r, FitRejection::kImplausible, format("the accelerometer reads %.3f g at rest, not 1 g: check the sensor", mean.norm()));
    }
    if (std::abs(q.pitch_span_deg) > 5.0 || std::abs(q.roll_span_deg) > 5.0) {
      return reject(r, FitRejection::kImplausible, format("tilt %.1f/%.1f deg is too large for a leveling offset: is the surface level?",
                              q.pitch_span_deg, q.roll_span_deg));
    }
    // Zeroes sensor bias and mounting tilt together: after this, this surface reads level.
    rec.table.acc_offset_g = mean - Vec3(0, 0, -1);
  }
  r.accepted = true;
  return r;
}

// The accelerometer is a gravity reference only while the unit is not accelerated: a hand moving
// it adds its own acceleration, which tilts "down" by atan(a / g) (0.1 g is 5.7 deg). |f| = 1 g
// is necessary for a gravity reference, not sufficient, so the fit is also robust to what passes.
constexpr double kAlignmentGravityTolerance_g = 0.05;
// Tukey's biweight (95 % efficiency on Gaussian residuals) after Huber passes: Huber is convex,
// so a bad start cannot pull it into a wrong minimum; Tukey then gives gross outliers no weight.
constexpr double kHuber = 1.345;
constexpr double kTukey = 4.685;
constexpr int kHuberPasses = 3;
constexpr int kReweightPasses = 12;
// The residual scale is never taken below this (sin of the dip): noise-free data would otherwise
// be weighted by their rounding errors.
constexpr double kMinDipScale = 2e-4;
// Below this share of the samples agreeing on one dip the data set is not a tumble in a steady
// field with a gravity reference, whatever rotation comes out.
constexpr double kMinInlierShare = 0.6;

double median_of(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Gauss-Newton on (rotation, sin dip): residual_i = d_i . (R u_i) - s, with u_i the unit
// calibrated field and d_i the unit "down" from the accelerometer. Perturbing R by a small
// rotation w gives d . ((I + [w]x) R u) = d . (R u) + w . ((R u) x d), so the Jacobian row is
// [((R u) x d)^T, -1]. Iteratively reweighted (Huber, then Tukey, scale from the median absolute
// residual): a magnetic disturbance during part of the tumble, or a hand's acceleration that the
// 1 g gate let through, changes the dip of those samples only, and a plain least-squares fit
// turns them into a rotation.
FitResult fit_alignment(std::span<const HeldSample> s, FitResult r) {
  FitQuality& q = r.quality;
  const Calibration& base = r.record.table;
  std::vector<Vec3> u, d;
  std::vector<HeldSample> used;
  u.reserve(s.size());
  d.reserve(s.size());
  used.reserve(s.size());
  for (const HeldSample& h : s) {
    const Vec3 f = base.apply_acc(h.acc_g);
    if (std::abs(f.norm() - 1.0) > kAlignmentGravityTolerance_g) continue;
    used.push_back(h);
    u.push_back((base.soft_iron * (h.mag_G - base.hard_iron_G)).normalized());
    d.push_back(-f.normalized());
  }
  const std::size_t accelerated = s.size() - used.size();
  q.left_out_count = accelerated;
  spread(used.empty() ? s : std::span<const HeldSample>(used), q);
  if (used.size() < kMinAlignmentSamples) {
    return reject(r, FitRejection::kTooFewSamples,
                  format("too few samples (%.0f < %.0f, %.0f left out: not at 1 g +/- 0.05 g, the unit was accelerated): tumble "
                         "the unit slowly through more orientations",
                         static_cast<double>(used.size()), static_cast<double>(kMinAlignmentSamples), static_cast<double>(accelerated)));
  }
  if (q.pitch_span_deg < 60.0 || q.roll_span_deg < 60.0) {
    return reject(r, FitRejection::kLowCoverage, format("too little tilt for alignment (pitch span %.0f deg, roll span %.0f deg): tumble the unit "
                            "nose up and down and wings left and right, beyond +/-30 deg",
                            q.pitch_span_deg, q.roll_span_deg));
  }
  // Without the iron correction the field directions are wrong by up to asin(|hard iron| / |B|),
  // in a pattern that follows the attitude, and the fit takes it for a rotation.
  if (!has_iron_calibration(r.record)) {
    return reject(r, FitRejection::kImplausible, "alignment needs the hard/soft-iron calibration first: run --method ellipsoid on the tumble "
                                                "into the same store, then --method alignment");
  }
  const std::size_t n = u.size();
  Mat3 rot = Mat3::Identity();
  double sin_dip = 0.0;
  for (std::size_t i = 0; i < n; ++i) sin_dip += d[i].dot(u[i]);
  sin_dip /= static_cast<double>(n);
  std::vector<double> weight(n, 1.0), residual(n, 0.0), spread_of(n, 0.0);
  double scale = 0.0;
  int iterations = 0;
  for (int pass = 0; pass <= kReweightPasses; ++pass) {
    for (int iteration = 0; iteration < 20; ++iteration) {
      Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
      Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
      for (std::size_t i = 0; i < n; ++i) {
        if (weight[i] <= 0.0) continue;
        const Vec3 v = rot * u[i];
        Eigen::Vector4d row;
        row << v.cross(d[i]), -1.0;
        jtj += weight[i] * row * row.transpose();
        jtr += weight[i] * row * (d[i].dot(v) - sin_dip);
      }
      const Eigen::Vector4d step = jtj.ldlt().solve(-jtr);
      const Vec3 w = step.head<3>();
      if (!step.allFinite()) return reject(r, FitRejection::kImplausible, "alignment did not converge: tumble the unit through more orientations");
      if (w.norm() > 1e-12) rot = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * rot;
      sin_dip += step[3];
      ++iterations;
      if (w.norm() < 1e-10) break;
    }
    for (std::size_t i = 0; i < n; ++i) {
      residual[i] = d[i].dot(rot * u[i]) - sin_dip;
      spread_of[i] = std::abs(residual[i]);
    }
    if (pass == kReweightPasses) break;
    scale = std::max(1.4826 * median_of(spread_of), kMinDipScale);
    for (std::size_t i = 0; i < n; ++i) {
      const double z = residual[i] / scale;
      if (pass < kHuberPasses) {
        weight[i] = std::abs(z) <= kHuber ? 1.0 : kHuber / std::abs(z);
      } else {
        weight[i] = std::abs(z) < kTukey ? std::pow(1.0 - (z / kTukey) * (z / kTukey), 2) : 0.0;
      }
    }
  }
  // The dip's consistency over the samples that agree (Tukey weight > 0), and how many do.
  double sum_sq = 0.0;
  std::size_t inliers = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (weight[i] <= 0.0) continue;
    sum_sq += residual[i] * residual[i];
    ++inliers;
  }
  const double rms = inliers > 0 ? std::sqrt(sum_sq / static_cast<double>(inliers)) : INFINITY;
  q.iterations = iterations;
  q.sample_count = inliers;
  q.left_out_count = accelerated + (n - inliers);
  q.rms_residual_mG = rms * 1e3 * (r.record.field_G > 0 ? r.record.field_G : 1.0);  // dip residual as field, mG
  const double angle_deg = rad_to_deg(Eigen::AngleAxisd(rot).angle());
  q.misalignment_deg = angle_deg;
  if (static_cast<double>(inliers) < kMinInlierShare * static_cast<double>(n)) {
    return reject(r, FitRejection::kImplausible, format("the dip agrees on only %.0f of %.0f samples: the field changed during the tumble "
                            "(steel or a current nearby) or the unit was accelerated; tumble it slowly, away from steel, and repeat",
                            static_cast<double>(inliers), static_cast<double>(n)));
  }
  if (angle_deg > 10.0) {
    return reject(r, FitRejection::kImplausible, format("misalignment of %.1f deg is implausible for a mounted unit: check the sensor axes", angle_deg));
  }
  if (rad_to_deg(rms) > 1.0) {
    return reject(r, FitRejection::kImplausible, format("the dip varies by %.2f deg rms after alignment: the unit was accelerated or steel moved "
                            "nearby; tumble it slowly and repeat", rad_to_deg(rms)));
  }
  r.record.table.mag_to_acc = rot;
  r.record.table.calibrated = true;
  r.accepted = true;
  return r;
}

}  // namespace

double sphere_coverage_pct(std::span<const Eigen::Vector3d> directions) {
  std::bitset<kCoverageCells> cells;
  for (const Vec3& u : directions) {
    if (u.allFinite()) cells.set(cell_of(u));
  }
  return 100.0 * static_cast<double>(cells.count()) / kCoverageCells;
}

FitResult fit(std::span<const HeldSample> samples, const CalibratorOptions& options, const CalibrationRecord& base) {
  FitResult r;
  r.record = base;
  r.quality.expected_field_G = options.expected_field_G;
  r.quality.sample_count = samples.size();
  if (any_non_finite(samples)) return reject(r, FitRejection::kImplausible, "samples contain NaN or infinity: check the recording and the sensor");
  switch (options.method) {
    case CalibrationMethod::kEllipsoid: return fit_ellipsoid(samples, options, r);
    case CalibrationMethod::kPlanar: return fit_planar(samples, options, r);
    case CalibrationMethod::kLevel: return fit_level(samples, options, r);
    case CalibrationMethod::kAlignment: return fit_alignment(samples, r);
    default: return reject(r, FitRejection::kImplausible, "unknown calibration method");
  }
}

}  // namespace calibration_fit

void Calibrator::update_coverage() {
  const Eigen::Vector3d centre = 0.5 * (box_min_ + box_max_);
  cells_.reset();
  for (std::size_t i = 0; i < count_; ++i) {
    const Eigen::Vector3d d = held_[i].mag_G - centre;
    if (d.norm() > 0) cells_.set(calibration_fit::cell_of(d.normalized()));
  }
}

void Calibrator::restart(const CalibratorOptions& options) {
  options_ = options;
  count_ = 0;
  state_ = CollectionState::kCollecting;
  box_min_.setZero();
  box_max_.setZero();
  cells_.reset();
  last_accept_ns_ = 0;
  non_finite_ = 0;
  faulty_ = 0;
  saturated_ = 0;
  first_non_finite_s_ = 0.0;
  previous_count_ = 0;
  second_difference_sq_.setZero();
  second_difference_count_ = 0;
}

CollectionState Calibrator::add(const SensorSample& sample) {
  if (state_ != CollectionState::kCollecting) return state_;
  HeldSample h{sample.mag_G, sample.acc_g, sample.tilt_pitch_deg, sample.tilt_roll_deg};
  const bool finite = h.mag_G.allFinite() && h.acc_g.allFinite() && std::isfinite(h.tilt_pitch_deg) &&
                      std::isfinite(h.tilt_roll_deg);
  if (!finite) {
    if (non_finite_ == 0) first_non_finite_s_ = to_seconds(sample.time_ns);
    ++non_finite_;
    // Held anyway (when room): the fit rejects a data set with NaN rather than hiding it.
    if (count_ < kCapacity) held_[count_++] = h;
    if (count_ == kCapacity) state_ = CollectionState::kFull;
    return state_;
  }
  // A conversion at an ADC rail is not the field: the set or the reset reading was clipped, so
  // (Vset - Vreset) / 2 is wrong by up to the clipped part -- an outlier of tens of mG that the
  // fit cannot tell from a disturbance. Left out and counted; the coverage is what is left.
  if ((sample.flags & (flag::kMagSaturated | flag::kAccSaturated)) != 0) {
    ++saturated_;
    previous_count_ = 0;
    return state_;
  }
  // |field| beyond mag.max_field_G is not a fault here: before calibration the raw field is the
  // Earth's plus the installation's, and hard iron the size of the Earth field takes it past
  // 1 G. The fit itself judges it (fitted field 150..950 mG, hard iron <= 1 G).
  if ((sample.flags & ((flag::kMagFaults & ~flag::kMagOutOfRange) | flag::kAccFaults)) != 0) {
    ++faulty_;
    previous_count_ = 0;  // no second difference across a fault
    return state_;
  }
  if (previous_count_ == 2) {
    second_difference_sq_ += (h.mag_G - 2.0 * previous_[1] + previous_[0]).cwiseAbs2();
    ++second_difference_count_;
  }
  previous_[0] = previous_[1];
  previous_[1] = h.mag_G;
  previous_count_ = std::min<std::size_t>(2, previous_count_ + 1);
  if (count_ == 0) last_accept_ns_ = sample.time_ns;
  bool keep = true;
  if (options_.method != CalibrationMethod::kLevel && count_ > 0) {
    // The field radius from the spread so far (at least 0.1 G, so the first samples are not all
    // crowded together before the spread is known).
    const double radius = std::max(0.5 * (box_max_ - box_min_).maxCoeff(), 0.1);
    const double min_sq = std::pow(options_.separation_fraction * radius, 2);
    for (std::size_t i = 0; i < count_ && keep; ++i) keep = (held_[i].mag_G - h.mag_G).squaredNorm() >= min_sq;
  }
  if (keep) {
    if (count_ == 0) {
      box_min_ = box_max_ = h.mag_G;
    } else {
      box_min_ = box_min_.cwiseMin(h.mag_G);
      box_max_ = box_max_.cwiseMax(h.mag_G);
    }
    held_[count_++] = h;
    last_accept_ns_ = sample.time_ns;
    if (options_.method != CalibrationMethod::kLevel) update_coverage();
    if (count_ == kCapacity) state_ = CollectionState::kFull;
  } else if (to_seconds(sample.time_ns - last_accept_ns_) > options_.timeout_s) {
    state_ = CollectionState::kTimedOut;
  }
  return state_;
}

std::string Calibrator::stop_reason() const {
  char text[200];
  switch (state_) {
    case CollectionState::kCollecting: return "collecting";
    case CollectionState::kFull:
      std::snprintf(text, sizeof text, "buffer full (%zu samples)", count_);
      return text;
    case CollectionState::kTimedOut:
      std::snprintf(text, sizeof text, "no new orientation for %.0f s (coverage %.0f %%): keep turning the unit",
                    options_.timeout_s, coverage_pct());
      return text;
  }
  return "?";
}

double Calibrator::measured_noise_mG() const {
  if (second_difference_count_ == 0) return 0.0;
  const Eigen::Vector3d var = second_difference_sq_ / (6.0 * static_cast<double>(second_difference_count_));
  return 1000.0 * std::sqrt(var.mean());  // rms over the axes, per axis
}

FitResult Calibrator::fit(const CalibrationRecord& base) const {
  CalibratorOptions options = options_;
  if (options.measured_noise_mG <= 0.0) options.measured_noise_mG = measured_noise_mG();
  return calibration_fit::fit(samples(), options, base);
}

}  // namespace strapdown
