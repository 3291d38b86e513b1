// The reports of `srwave rd` (rd_report.h).
#include "rd_report.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "codec_cli.h"
#include "srwave/file_util.h"

namespace srwave::cli {
namespace {

// Quotes a string for a gnuplot single-quoted literal.
std::string gp_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

// Runs `gnuplot script` with its output in `log`; returns its exit status (127: not found).
int run_gnuplot(const std::string& script, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      ::close(fd);
    }
    ::execlp("gnuplot", "gnuplot", script.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  if (::waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A temporary folder, removed with everything in it when this goes out of scope.
struct TempFolder {
  std::filesystem::path path;
  TempFolder() {
    std::error_code ec;
    std::string pattern = (std::filesystem::temp_directory_path(ec) / "srwave-rd-XXXXXX").string();
    if (::mkdtemp(pattern.data())) path = pattern;
  }
  ~TempFolder() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

// log(bytes) interpolated linearly in PSNR between the two srwave points around Draco's; the
// first crossing of the curve in order of bytes.
void find_crossing(const std::vector<const RdPoint*>& curve, Match& m) {
  const double target = m.draco->psnr_input;
  for (const RdPoint* p : curve)
    if (!(m.best_psnr >= p->psnr_input)) m.best_psnr = p->psnr_input;
  if (curve.empty() || !(m.best_psnr >= target)) return;
  m.reached = true;
  if (curve.front()->psnr_input >= target) {
    m.upper_bound = true;
    m.srwave_bytes = double(curve.front()->bytes);
  } else {
    for (size_t i = 1; i < curve.size(); ++i) {
      const RdPoint &a = *curve[i - 1], &b = *curve[i];
      if (!(b.psnr_input >= target)) continue;
      const double t = (target - a.psnr_input) / (b.psnr_input - a.psnr_input);
      m.srwave_bytes = std::exp(std::log(double(a.bytes)) +
                                t * (std::log(double(b.bytes)) - std::log(double(a.bytes))));
      break;
    }
  }
  m.ratio = m.srwave_bytes / double(m.draco->bytes);
}

std::string number(double x, int digits) {
  if (std::isnan(x)) return "";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return fmt::format("{:.{}f}", x, digits);
}

std::string rd_csv(const std::vector<RdPoint>& points, const DistanceReport& floor) {
  std::string csv =
      "codec,param,bytes,bpv,psnr_input_db,psnr_sr_db,hausdorff_rel,encode_s,decode_s\n";
  // The SR mesh itself against the input: the remeshing floor (no bytes, no coding).
  csv += fmt::format("sr_mesh,floor,,,{},,{},,\n", number(floor.psnr_db, 4),
                     number(floor.hausdorff_relative, 8));
  for (const RdPoint& p : points)
    csv += fmt::format("{},{},{},{},{},{},{},{},{}\n", p.codec, p.param, p.bytes, number(p.bpv, 5),
                       number(p.psnr_input, 4), number(p.psnr_sr, 4), number(p.hausdorff_rel, 8),
                       number(p.encode_s, 4), number(p.decode_s, 4));
  return csv;
}

std::string match_text(const Match& m, double floor_psnr) {
  const RdPoint& d = *m.draco;
  std::string s = fmt::format("at Draco's {}-bit PSNR ({:.2f} dB, {} bytes, {:.3f} bpv): ", d.param,
                              d.psnr_input, d.bytes, d.bpv);
  if (m.reached) {
    s += fmt::format("srwave {}{:.0f} bytes, ratio {}{:.3f}", m.upper_bound ? "<= " : "",
                     m.srwave_bytes, m.upper_bound ? "<= " : "", m.ratio);
    if (!std::isnan(m.target_ratio))
      s += fmt::format(" (target <= {:.3f}: {})", m.target_ratio,
                       m.ratio <= m.target_ratio ? "pass" : "fail");
  } else {
    s += fmt::format("srwave never reaches it (best {:.2f} dB, {:.2f} dB short); ", m.best_psnr,
                     d.psnr_input - m.best_psnr);
    s += m.floor_limited
             ? fmt::format("the remeshing floor ({:.2f} dB) is {:.2f} dB below it", floor_psnr,
                           d.psnr_input - floor_psnr)
             : fmt::format("the remeshing floor ({:.2f} dB) is above it: higher rates needed",
                           floor_psnr);
  }
  return s;
}

nlohmann::json match_json(const Match& m) {
  return {{"draco_bits", std::stoi(m.draco->param)},
          {"draco_bytes", m.draco->bytes},
          {"draco_bpv", m.draco->bpv},
          {"draco_psnr_db", finite_or_null(m.draco->psnr_input)},
          {"reached", m.reached},
          {"upper_bound", m.upper_bound},
          {"srwave_bytes", finite_or_null(m.srwave_bytes)},
          {"ratio", finite_or_null(m.ratio)},
          {"target_ratio", finite_or_null(m.target_ratio)},
          {"pass", m.reached && !std::isnan(m.target_ratio) && m.ratio <= m.target_ratio},
          {"srwave_best_psnr_db", finite_or_null(m.best_psnr)},
          {"floor_limited", m.floor_limited}};
}

Status write_plot(const std::string& output, const std::string& title,
                  const std::vector<RdPoint>& points, double floor_psnr) {
  TempFolder tmp;
  if (tmp.path.empty())
    return make_error(ErrorCode::kIo, "--plot: cannot create a temporary folder");
  const std::string dir = tmp.path.string();
  // Curves in order of size (the whole stream is not always the largest file: an encoding
  // without a budget may choose other base-mesh bits).
  std::vector<const RdPoint*> order;
  for (const RdPoint& p : points) order.push_back(&p);
  std::stable_sort(order.begin(), order.end(),
                   [](const RdPoint* x, const RdPoint* y) { return x->bytes < y->bytes; });
  std::string srwave, sr, draco;
  for (const RdPoint* point : order) {
    const RdPoint& p = *point;
    if (!std::isfinite(p.psnr_input) || !(p.bpv > 0)) continue;
    if (p.codec == "srwave") {
      srwave += fmt::format("{} {}\n", p.bpv, p.psnr_input);
      if (std::isfinite(p.psnr_sr)) sr += fmt::format("{} {}\n", p.bpv, p.psnr_sr);
    } else {
      draco += fmt::format("{} {} {}\n", p.bpv, p.psnr_input, p.param);
    }
  }
  std::string plots;
  auto add = [&](const std::string& data, const std::string& name,
                 const std::string& style) -> Status {
    if (data.empty()) return Ok{};
    const std::string path = dir + "/" + name + ".dat";
    SRWAVE_TRY(write_file_atomically(path, data));
    plots += (plots.empty() ? "" : ", ") + gp_quote(path) + " " + style;
    return Ok{};
  };
  SRWAVE_TRY(add(srwave, "srwave",
                 "using 1:2 with linespoints lw 2 pt 7 title 'srwave, against the input'"));
  SRWAVE_TRY(add(sr, "srwave_sr",
                 "using 1:2 with linespoints dt 2 pt 6 title 'srwave, against its SR mesh'"));
  SRWAVE_TRY(add(draco, "draco",
                 "using 1:2 with linespoints lw 2 pt 5 title 'Draco (bits), against the input'"));
  if (!draco.empty())
    plots += ", " + gp_quote(dir + "/draco.dat") + " using 1:2:3 with labels offset 0,1 notitle";
  if (plots.empty()) return make_error(ErrorCode::kInvalidArgument, "--plot: no point to plot");
  if (std::isfinite(floor_psnr))
    plots +=
        fmt::format(", {} with lines dt 2 lw 2 lc rgb 'gray30' title 'remeshing floor ({:.2f} dB)'",
                    floor_psnr, floor_psnr);
  const std::string png = dir + "/plot.png";
  const std::string script = fmt::format(
      "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {{\n"
      "  set terminal pngcairo size 900,600\n"
      "}} else {{\n"
      "  set terminal png size 900,600\n"
      "}}\n"
      "set output {}\n"
      "set title {} noenhanced\n"
      "set logscale x 2\n"
      "set xlabel 'bits per input vertex'\n"
      "set ylabel 'PSNR (dB), bbox-diagonal peak'\n"
      "set grid\n"
      "set key bottom right\n"
      "plot {}\n",
      gp_quote(png), gp_quote(title), plots);
  SRWAVE_TRY(write_file_atomically(dir + "/plot.gp", script));
  const int status = run_gnuplot(dir + "/plot.gp", dir + "/gnuplot.log");
  if (status == 127)
    return make_error(ErrorCode::kIo,
                      "--plot: gnuplot not found (scripts/setup.sh installs gnuplot-nox)");
  auto image = read_file_bytes(png);
  if (status != 0 || !image || image->empty()) {
    std::string why;
    if (auto log = read_file_bytes(dir + "/gnuplot.log"); log && !log->empty()) {
      why.assign(log->begin(), log->end());
      why.erase(std::remove(why.begin(), why.end(), '\r'), why.end());
      std::replace(why.begin(), why.end(), '\n', ' ');
    }
    return make_error(ErrorCode::kIo, fmt::format("--plot: gnuplot failed (status {}){}{}", status,
                                                  why.empty() ? "" : ": ", why));
  }
  return write_file_atomically(output, std::string_view(image->data(), image->size()));
}

}  // namespace srwave::cli
