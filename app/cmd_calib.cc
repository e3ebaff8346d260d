// hullcast calib show|convert: inspect calibration files and convert between
// projection-matrix text, OpenCV YAML and the studio calibration (DESIGN.md §5).
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "app/command.h"
#include "core/calibration_io.h"

namespace hullcast::app {
namespace {

struct CalibArgs {
  std::vector<std::string> show_files;
  std::vector<std::string> convert_files;
  std::string to;
  std::string out;
  int width = 0;
  int height = 0;
};

std::string Number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.10g", v == 0.0 ? 0.0 : v);  // no "-0"
  return buf;
}

std::string Row(const Eigen::RowVectorXd& row) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < row.size(); ++i) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), " %16s", Number(row(i)).c_str());
    s += buf;
  }
  return s + " ]";
}

void PrintMatrix(std::ostream& os, const char* label, const Eigen::MatrixXd& m) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    char head[32];
    std::snprintf(head, sizeof(head), "  %-12s", r == 0 ? label : "");
    os << head << Row(m.row(r)) << "\n";
  }
}

void PrintCamera(std::ostream& os, const CameraCalibration& cal, const std::string& path, CalibrationFormat format) {
  const Camera& c = cal.camera;
  os << cal.id << "  (" << path << ", " << CalibrationFormatName(format) << ")\n";
  if (c.width > 0 && c.height > 0) {
    os << "  size        " << c.width << " x " << c.height << "\n";
  } else {
    os << "  size        unknown (a projection-matrix file has none: pass --width and --height)\n";
  }
  PrintMatrix(os, "K", c.K);
  if (c.distortion.IsZero()) {
    os << "  distortion  none\n";
  } else {
    const int n = c.distortion.IsRational() ? 8 : 5;
    os << "  distortion  " << (n == 8 ? "k1 k2 p1 p2 k3 k4 k5 k6" : "k1 k2 p1 p2 k3") << "\n";
    PrintMatrix(os, "", Eigen::Map<const Eigen::RowVectorXd>(c.distortion.coeffs.data(), n));
  }
  PrintMatrix(os, "R", c.cam_from_world.rotation);
  PrintMatrix(os, "t", c.cam_from_world.translation.transpose());
  PrintMatrix(os, "centre", c.Center().transpose());
  // Size aside (reported above), anything Validate rejects is worth a warning.
  if (c.width > 0 && c.height > 0) {
    const Status valid = c.Validate();
    if (!valid.ok()) os << "  warning     " << valid.message() << "\n";
  }
}

int Show(const CalibArgs& args) {
  CalibrationReadOptions options;
  options.width = args.width;
  options.height = args.height;
  if (const Status s = options.Validate(); !s.ok()) {
    std::cerr << "hullcast calib show: " << s.message() << "\n";
    return 2;
  }
  int exit_code = 0;
  bool first = true;
  for (const std::string& path : args.show_files) {
    const auto format = DetectCalibrationFormat(path);
    const auto cameras = format.ok() ? ReadCalibration(path, options) : Result<std::vector<CameraCalibration>>(format.status());
    if (!cameras.ok()) {
      std::cerr << "hullcast calib show: " << cameras.status().message() << "\n";
      exit_code = 1;
      continue;  // the other files are still worth showing
    }
    for (const CameraCalibration& cal : *cameras) {
      if (!first) std::cout << "\n";
      first = false;
      PrintCamera(std::cout, cal, path, *format);
    }
  }
  return exit_code;
}

int Convert(const CalibArgs& args) {
  const auto to = ParseCalibrationFormat(args.to);
  if (!to.ok()) {
    std::cerr << "hullcast calib convert: --to: " << to.status().message() << "\n";
    return 2;
  }
  CalibrationReadOptions options;
  options.width = args.width;
  options.height = args.height;
  if (const Status s = options.Validate(); !s.ok()) {
    std::cerr << "hullcast calib convert: " << s.message() << "\n";
    return 2;
  }
  std::vector<CameraCalibration> cameras;
  for (const std::string& path : args.convert_files) {
    auto read = ReadCalibration(path, options);
    if (!read.ok()) {
      std::cerr << "hullcast calib convert: " << read.status().message() << "\n";
      return 1;
    }
    for (auto& c : *read) cameras.push_back(std::move(c));
  }
  if (*to != CalibrationFormat::kProjectionText) {
    for (const CameraCalibration& c : cameras) {
      if (c.camera.width <= 0 || c.camera.height <= 0) {
        std::cerr << "hullcast calib convert: " << c.id << ": image size unknown; " << CalibrationFormatName(*to)
                  << " needs it: pass --width and --height\n";
        return 1;
      }
    }
  }
  if (const Status s = WriteCalibration(args.out, *to, cameras); !s.ok()) {
    std::cerr << "hullcast calib convert: " << s.message() << "\n";
    return 1;
  }
  std::cout << "wrote " << cameras.size() << " camera" << (cameras.size() == 1 ? "" : "s") << " as "
            << CalibrationFormatName(*to) << " to " << args.out << "\n";
  return 0;
}

RegisterCommand reg("calib", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<CalibArgs>();
  CLI::App* calib = root.add_subcommand("calib", "show and convert calibration files (3x4 txt, OpenCV YAML, studio)");
  calib->require_subcommand(1);

  CLI::App* show = calib->add_subcommand("show", "print size, K, distortion, R, t and the centre of every camera");
  show->add_option("files", args->show_files, "calibration files of any format")->required();
  show->add_option("--width", args->width, "image width for projection-matrix (txt) inputs")->check(CLI::PositiveNumber);
  show->add_option("--height", args->height, "image height for projection-matrix (txt) inputs")->check(CLI::PositiveNumber);
  show->callback([args, &ctx] { ctx.exit_code = Show(*args); });

  CLI::App* convert = calib->add_subcommand("convert", "convert calibration files between formats");
  convert->add_option("files", args->convert_files, "input calibration files of any format")->required();
  convert->add_option("--to", args->to, "output format: yaml (OpenCV), txt (3x4 matrix), studio (all cameras)")
      ->required()
      ->check(CLI::IsMember({"yaml", "txt", "studio"}));
  convert->add_option("--out", args->out,
                      "output file; a directory (one file per camera) for several cameras as yaml or txt")
      ->required();
  convert->add_option("--width", args->width, "image width for txt inputs (required for --to yaml|studio)")
      ->check(CLI::PositiveNumber);
  convert->add_option("--height", args->height, "image height for txt inputs")->check(CLI::PositiveNumber);
  convert->callback([args, &ctx] { ctx.exit_code = Convert(*args); });
});

}  // namespace
}  // namespace hullcast::app
