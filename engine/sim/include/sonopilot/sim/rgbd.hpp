#pragma once
// The RGB-D scene of the virtual patient: a subject lying on a bed under a ceiling camera, or sitting on a
// chair before a tripod camera, beside the robot, with people walking through and the light changing. The
// body (head, neck, shoulders and torso) takes its girth from the subject's neck and its height from the
// subject's seed. Ray-cast from simple solids; the depth has the noise of
// an active stereo camera (growing with the square of distance), holes and flying pixels at edges.
//
// Frames: everything is placed in the robot base frame (mm); the camera looks down from `cameraFromBase`.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "sonopilot/devices/rgbd_source.hpp"
#include "sonopilot/sim/subject.hpp"

namespace sonopilot::sim {

/// The simulated camera: RealSense D435-like colour intrinsics at 640x480 (the defaults of
/// devices::CameraIntrinsics), and its depth errors.
struct CameraSpec : devices::CameraIntrinsics {
    double noiseAt1mMm = 1.2;    ///< depth noise sigma at 1 m; it grows with the square of the distance
    double holeFraction = 0.01;  ///< random dropouts (depth 0)
    double maxDepthMm = 4000.0;
};

struct PersonTruth {
    int id = 0;                      ///< 0: the patient
    cv::Rect box;                    ///< visible pixels' bounding box
    cv::Point2d nosePx{-1.0, -1.0};  ///< -1 where not visible
    std::array<cv::Point2d, 2> shouldersPx{cv::Point2d(-1.0, -1.0),
                                           cv::Point2d(-1.0, -1.0)};  ///< left, right
};

struct RgbdFrame {
    cv::Mat colour;   ///< CV_8UC3 BGR
    cv::Mat depthMm;  ///< CV_16UC1, millimetres along the optical axis, 0 = no data
    double tS = 0.0;
    std::vector<PersonTruth> persons;
    Eigen::Vector3d neckTargetMm = Eigen::Vector3d::Zero();  ///< the CCA's skin point, robot base frame
    bool postureOk =
        true;  ///< lying straight enough for the neck to be approached (head turn under 15 degrees)
};

enum class Posture { Lying, Sitting };

struct SceneSpec {
    int walkers = 1;  ///< other people crossing the scene
    bool lightChanges = true;
    Posture posture = Posture::Lying;
};

/// The body's size relative to the reference adult: girth from the neck radius, height drawn from the seed
/// (0.9 to 1.1, the spread of adult stature).
struct BodySize {
    double girth = 1.0;
    double height = 1.0;
};
[[nodiscard]] BodySize bodySizeOf(const Subject& subject);

class RgbdScene {
public:
    RgbdScene(const Subject& subject, SceneSpec scene = {}, CameraSpec camera = {});
    [[nodiscard]] const RgbdFrame& render(double tS);
    [[nodiscard]] const CameraSpec& camera() const noexcept { return camera_; }
    [[nodiscard]] const Eigen::Isometry3d& cameraFromBase() const noexcept { return cameraFromBase_; }
    [[nodiscard]] const Eigen::Isometry3d& baseFromPatient() const noexcept { return baseFromPatient_; }

private:
    Subject subject_;
    SceneSpec scene_;
    CameraSpec camera_;
    BodySize body_;
    Eigen::Isometry3d cameraFromBase_;
    Eigen::Isometry3d baseFromPatient_;
    RgbdFrame frame_;
    cv::Mat ids_;     // CV_8UC1 person id + 1 per pixel, 0 for none
    cv::Mat depthF_;  // CV_32FC1 clean depth
};

/// The scene as an RGB-D device: the same interface as a depth camera's driver or a TUM recording (backend
/// "sim"), frames at `fps` of simulated time; the ground truth of the last frame stays available for tests.
class SimRgbdSource final : public devices::RgbdSource {
public:
    SimRgbdSource(const Subject& subject, SceneSpec scene = {}, CameraSpec camera = {}, double fps = 30.0);
    [[nodiscard]] std::string_view backend() const override { return "sim"; }
    [[nodiscard]] devices::RgbdReadResult next() override;
    [[nodiscard]] devices::CameraIntrinsics intrinsics() const override;
    /// The last frame with its ground truth; null before the first next().
    [[nodiscard]] const RgbdFrame* truth() const noexcept { return last_; }
    [[nodiscard]] const RgbdScene& scene() const noexcept { return scene_; }

private:
    RgbdScene scene_;
    double fps_;
    std::uint64_t index_ = 0;
    const RgbdFrame* last_ = nullptr;
    std::string origin_;
};

/// Writes frames in the TUM RGB-D layout: rgb/ and depth/ PNGs named by timestamp, rgb.txt and depth.txt,
/// depth as 16-bit PNG with 5 units per mm (TUM's 5000 per metre), and groundtruth.jsonl, one line per frame.
void writeTum(RgbdScene& scene, int frames, double fps, const std::string& dir);

}  // namespace sonopilot::sim
