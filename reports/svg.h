// The SVG drawing helpers of the report's figures: a palette, number text, a plotting frame with
// axes, and the document wrapper.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

namespace pcid::reports::svg {

inline const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                      "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

inline std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// A plotting frame: data coordinates to pixels, with axes and ticks.
struct Frame {
  double x0, y0, w, h;            // pixel box of the plot area
  double xmin, xmax, ymin, ymax;  // data range
  bool logx = false, logy = false;
  double X(double x) const {
    const double t =
        logx ? (std::log10(x) - std::log10(xmin)) / (std::log10(xmax) - std::log10(xmin))
             : (x - xmin) / (xmax - xmin);
    return x0 + std::clamp(t, 0.0, 1.0) * w;
  }
  double Y(double y) const {
    const double t =
        logy ? (std::log10(y) - std::log10(ymin)) / (std::log10(ymax) - std::log10(ymin))
             : (y - ymin) / (ymax - ymin);
    return y0 + h - std::clamp(t, 0.0, 1.0) * h;
  }
};

// xticks = 0 leaves the x axis without ticks (bar charts).
inline void Axes(std::ostringstream& o, const Frame& f, const std::string& xlabel,
                 const std::string& ylabel, int xticks = 5, int yticks = 5) {
  o << "<rect x='" << f.x0 << "' y='" << f.y0 << "' width='" << f.w << "' height='" << f.h
    << "' fill='none' stroke='#444'/>";
  auto tick = [&](bool xaxis, double v) {
    if (xaxis) {
      const double px = f.X(v);
      o << "<line x1='" << px << "' y1='" << f.y0 + f.h << "' x2='" << px << "' y2='"
        << f.y0 + f.h + 4 << "' stroke='#444'/><text x='" << px << "' y='" << f.y0 + f.h + 16
        << "' font-size='10' text-anchor='middle'>" << Num(v) << "</text>";
    } else {
      const double py = f.Y(v);
      o << "<line x1='" << f.x0 - 4 << "' y1='" << py << "' x2='" << f.x0 << "' y2='" << py
        << "' stroke='#444'/><text x='" << f.x0 - 6 << "' y='" << py + 3
        << "' font-size='10' text-anchor='end'>" << Num(v) << "</text>";
    }
  };
  for (int axis = 0; axis < 2; ++axis) {
    const bool xa = axis == 0;
    if (xa && xticks == 0) continue;
    const bool lg = xa ? f.logx : f.logy;
    const double lo = xa ? f.xmin : f.ymin, hi = xa ? f.xmax : f.ymax;
    if (lg) {
      for (double d = std::floor(std::log10(lo)); d <= std::ceil(std::log10(hi)); d += 1.0) {
        const double v = std::pow(10.0, d);
        if (v >= lo * 0.999 && v <= hi * 1.001) tick(xa, v);
      }
    } else {
      const int n = xa ? xticks : yticks;
      for (int i = 0; i <= n; ++i) tick(xa, lo + (hi - lo) * i / n);
    }
  }
  o << "<text x='" << f.x0 + f.w / 2 << "' y='" << f.y0 + f.h + 32
    << "' font-size='11' text-anchor='middle'>" << xlabel << "</text>";
  o << "<text x='" << f.x0 - 50 << "' y='" << f.y0 + f.h / 2 << "' font-size='11' "
    << "text-anchor='middle' transform='rotate(-90 " << f.x0 - 50 << " " << f.y0 + f.h / 2 << ")'>"
    << ylabel << "</text>";
}

inline std::string Svg(double width, double height, const std::string& body) {
  std::ostringstream o;
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height
    << "' viewBox='0 0 " << width << " " << height << "' font-family='sans-serif'>" << body
    << "</svg>";
  return o.str();
}

// The T of PushT (scale 30: the bar 120 x 30 on top of the 30 x 90 stem; times `scale`) at pose
// (x, y, angle), as an SVG polygon's points, the table's 512 px mapped onto `size`.
inline std::string TeePoints(double x, double y, double angle, double size, double scale = 1.0) {
  static const double kOutline[8][2] = {{-60, 0},  {60, 0},    {60, 30},  {15, 30},
                                        {15, 120}, {-15, 120}, {-15, 30}, {-60, 30}};
  const double c = scale * std::cos(angle), s = scale * std::sin(angle), k = size / 512.0;
  std::ostringstream o;
  for (const auto& v : kOutline) {
    o << k * (x + c * v[0] - s * v[1]) << "," << k * (y + s * v[0] + c * v[1]) << " ";
  }
  return o.str();
}

}  // namespace pcid::reports::svg
