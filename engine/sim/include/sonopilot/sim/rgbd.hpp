#pragma once
// The RGB-D scene of the virtual patient: a ceiling camera over a subject lying on a bed beside the robot,
// with people walking through and the light changing. Ray-cast from simple solids; the depth has the noise of
// an active stereo camera (growing with the square of distance), holes and flying pixels at edges.
//
// Frames: everything is placed in the robot base frame (mm); the camera looks down from `cameraFromBase`.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "sonopilot/sim/subject.hpp"

namespace sonopilot::sim {

struct CameraSpec {
    int width = 640;
    int height = 480;
    double fx = 615.0;  ///< RealSense D435-like colour intrinsics at 640x480
    double fy = 615.0;
    double cx = 320.0;
    double cy = 240.0;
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

struct SceneSpec {
    int walkers = 1;  ///< other people crossing the scene
    bool lightChanges = true;
};

class RgbdScene {
public:
    RgbdScene(const Subject& subject, SceneSpec scene = {}, CameraSpec camera = {});
    [[nodiscard]] const RgbdFrame& render(double tS);
    [[nodiscard]] const CameraSpec& camera() const noexcept { return camera_; }
    [[nodiscard]] const Eigen::Isometry3d& cameraFromBase() const noexcept { return cameraFromBase_; }

private:
    Subject subject_;
    SceneSpec scene_;
    CameraSpec camera_;
    Eigen::Isometry3d cameraFromBase_;
    Eigen::Isometry3d baseFromPatient_;
    RgbdFrame frame_;
    cv::Mat ids_;     // CV_8UC1 person id + 1 per pixel, 0 for none
    cv::Mat depthF_;  // CV_32FC1 clean depth
};

/// Writes frames in the TUM RGB-D layout: rgb/ and depth/ PNGs named by timestamp, rgb.txt and depth.txt,
/// depth as 16-bit PNG with 5 units per mm (TUM's 5000 per metre), and groundtruth.jsonl, one line per frame.
void writeTum(RgbdScene& scene, int frames, double fps, const std::string& dir);

}  // namespace sonopilot::sim
