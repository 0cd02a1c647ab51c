#include "sonopilot/sim/rgbd.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sonopilot/sim/anatomy.hpp"

namespace sonopilot::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A solid the camera sees: an ellipsoid (semi-axes, posed) or an axis-aligned box.
struct Solid {
    bool box = false;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // base from solid
    Eigen::Vector3d half = Eigen::Vector3d::Ones();          // semi-axes or half-extents, mm
    cv::Vec3f albedo{0.5F, 0.5F, 0.5F};                      // BGR, 0..1
    int person = -1;                                         // -1: not a person
};

// A solid prepared for one frame's rays from one origin: the origin in the solid's frame, and the rotation.
struct Prepared {
    const Solid* solid = nullptr;
    Eigen::Vector3d origin;        // the ray origin in the solid's frame
    Eigen::Matrix3d toSolid;       // rotation base -> solid
    Eigen::Vector3d scaledOrigin;  // ellipsoids: origin over the semi-axes
    double c = 0.0;                // ellipsoids: |scaledOrigin|^2 - 1
};

Prepared prepare(const Solid& s, const Eigen::Vector3d& origin) {
    Prepared p;
    p.solid = &s;
    p.toSolid = s.pose.linear().transpose();
    p.origin = p.toSolid * (origin - s.pose.translation());
    p.scaledOrigin = p.origin.cwiseQuotient(s.half);
    p.c = p.scaledOrigin.squaredNorm() - 1.0;
    return p;
}

// Nearest positive hit of the ray o + t d (t = depth along the optical axis); returns t or -1, and the
// normal.
double intersect(const Prepared& p, const Eigen::Vector3d& d, Eigen::Vector3d& normal) {
    const Solid& s = *p.solid;
    const Eigen::Vector3d& lo = p.origin;
    const Eigen::Vector3d ld = p.toSolid * d;
    if (s.box) {
        double tNear = -1e30;
        double tFar = 1e30;
        int axis = 0;
        for (int k = 0; k < 3; ++k) {
            if (std::abs(ld[k]) < 1e-12) {
                if (std::abs(lo[k]) > s.half[k]) {
                    return -1.0;
                }
                continue;
            }
            double t1 = (-s.half[k] - lo[k]) / ld[k];
            double t2 = (s.half[k] - lo[k]) / ld[k];
            if (t1 > t2) {
                std::swap(t1, t2);
            }
            if (t1 > tNear) {
                tNear = t1;
                axis = k;
            }
            tFar = std::min(tFar, t2);
        }
        if (tNear > tFar || tNear <= 0.0) {
            return -1.0;
        }
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        n[axis] = ld[axis] > 0.0 ? -1.0 : 1.0;
        normal = s.pose.linear() * n;
        return tNear;
    }
    const Eigen::Vector3d& so = p.scaledOrigin;
    const Eigen::Vector3d sd = ld.cwiseQuotient(s.half);
    const double a = sd.squaredNorm();
    const double b = 2.0 * so.dot(sd);
    const double c = p.c;
    const double disc = b * b - 4.0 * a * c;
    if (disc <= 0.0) {
        return -1.0;
    }
    const double t = (-b - std::sqrt(disc)) / (2.0 * a);
    if (t <= 0.0) {
        return -1.0;
    }
    const Eigen::Vector3d hit = lo + t * ld;
    normal = (s.pose.linear() * hit.cwiseQuotient(s.half.cwiseProduct(s.half))).normalized();
    return t;
}

Solid ellipsoidAt(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half, cv::Vec3f albedo, int person) {
    return Solid{.box = false, .pose = pose, .half = half, .albedo = albedo, .person = person};
}

Solid boxAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& half, cv::Vec3f albedo) {
    Solid s{.box = true, .half = half, .albedo = albedo};
    s.pose.translation() = centre;
    return s;
}

}  // namespace

BodySize bodySizeOf(const Subject& subject) {
    std::mt19937_64 rng(subject.seed * 0x9E3779B97F4A7C15ULL + 17U);
    return {.girth = subject.neckRadiusMm / Subject{}.neckRadiusMm,
            .height = std::uniform_real_distribution<double>(0.9, 1.1)(rng)};
}

RgbdScene::RgbdScene(const Subject& subject, SceneSpec scene, CameraSpec camera)
    : subject_(subject), scene_(scene), camera_(camera), body_(bodySizeOf(subject)) {
    Eigen::Matrix3d r;
    Eigen::Vector3d eye;
    Eigen::Vector3d up;  // the world direction that is up in the image
    if (scene_.posture == Posture::Lying) {
        // Supine beside the robot: the head towards base +x, the scanned side towards the robot; a ceiling
        // camera 1.3 m above the neck, image x towards the head.
        r.col(0) = -Eigen::Vector3d::UnitY();  // patient x (lateral, scanned side)
        r.col(1) = Eigen::Vector3d::UnitX();   // patient y (towards the head)
        r.col(2) = Eigen::Vector3d::UnitZ();   // patient z (anterior: up)
        baseFromPatient_.linear() = r;
        baseFromPatient_.translation() = Eigen::Vector3d(0.0, 330.0, -60.0);
        eye = Eigen::Vector3d(0.0, 420.0, 1250.0);
        up = Eigen::Vector3d::UnitY();
    } else {
        // Upright on a chair, facing base -y, the scanned side towards the robot at the base origin; a tripod
        // camera 1.3 m in front of the neck, a little above it and to the scanned side.
        r.col(0) = Eigen::Vector3d::UnitX();
        r.col(1) = Eigen::Vector3d::UnitZ();
        r.col(2) = -Eigen::Vector3d::UnitY();
        baseFromPatient_.linear() = r;
        baseFromPatient_.translation() = Eigen::Vector3d(-330.0, 0.0, -20.0);
        eye = baseFromPatient_ * Eigen::Vector3d(250.0, 250.0, 1250.0);
        up = Eigen::Vector3d::UnitZ();
    }
    const Eigen::Vector3d target = baseFromPatient_ * Eigen::Vector3d(0.0, -80.0, 0.0);
    Eigen::Matrix3d cam;
    cam.col(2) = (target - eye).normalized();
    cam.col(1) = (-up + up.dot(cam.col(2)) * cam.col(2)).normalized();  // image y: down
    cam.col(0) = cam.col(1).cross(cam.col(2));
    Eigen::Isometry3d baseFromCamera = Eigen::Isometry3d::Identity();
    baseFromCamera.linear() = cam;
    baseFromCamera.translation() = eye;
    cameraFromBase_ = baseFromCamera.inverse();
}

const RgbdFrame& RgbdScene::render(double tS) {
    const int w = camera_.width;
    const int h = camera_.height;
    frame_.tS = tS;
    frame_.colour.create(h, w, CV_8UC3);
    frame_.depthMm.create(h, w, CV_16UC1);
    ids_.create(h, w, CV_8UC1);
    depthF_.create(h, w, CV_32FC1);

    // The body in the patient frame, moved as the neck moves (breathing, head turns), then into the base
    // frame.
    const Subject& s = subject_;
    const double rNeck = s.neckRadiusMm;
    const Eigen::Isometry3d motion = neckMotionAt(s, tS);
    const auto place = [&](const Eigen::Vector3d& centre, bool moves) {
        Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
        p.translation() = centre;
        return moves ? baseFromPatient_ * motion * p : baseFromPatient_ * p;
    };
    const cv::Vec3f skin(0.55F, 0.65F, 0.82F);
    const cv::Vec3f gown(0.62F, 0.48F, 0.30F);
    const cv::Vec3f furniture(0.78F, 0.78F, 0.76F);
    // A box given in the patient frame (whose axes are base axes, up to sign, in both postures).
    const auto patientBox = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
        return boxAt(baseFromPatient_ * centre, baseFromPatient_.linear().cwiseAbs() * half, furniture);
    };
    const double g = body_.girth;
    const double hs = body_.height;
    std::vector<Solid> solids;
    const double backZ = -2.0 * rNeck - 15.0;  // the back of the body, on the bed or the chair's back
    const Eigen::Vector3d headCentre(0.0, 10.0 + 160.0 * hs, backZ + 90.0);
    const Eigen::Vector3d torsoCentre(0.0, -330.0 * hs, backZ + 105.0 * g);
    solids.push_back(
        ellipsoidAt(place({0.0, 10.0, -rNeck}, true), {rNeck, 75.0 * hs, rNeck}, skin, 0));  // neck
    solids.push_back(ellipsoidAt(place(headCentre, true), {75.0, 100.0 * hs, 90.0}, skin, 0));
    solids.push_back(
        ellipsoidAt(place(torsoCentre, false), {190.0 * g, 290.0 * hs, 115.0 * g}, gown, 0));  // torso
    if (scene_.posture == Posture::Lying) {
        solids.push_back(patientBox({0.0, -350.0, backZ - 250.0}, {380.0, 1100.0, 250.0}));  // the bed
    } else {
        const double seatY = torsoCentre.y() - 290.0 * hs;
        solids.push_back(patientBox({0.0, seatY - 30.0, backZ + 200.0}, {230.0, 30.0, 230.0}));  // seat
        solids.push_back(patientBox({0.0, seatY + 250.0, backZ - 25.0}, {230.0, 250.0, 20.0}));  // back
    }
    solids.push_back(
        boxAt({0.0, 0.0, -1400.0}, {4000.0, 4000.0, 10.0}, cv::Vec3f(0.35F, 0.40F, 0.42F)));  // floor
    solids.push_back(
        boxAt({0.0, 0.0, -700.0}, {90.0, 90.0, 700.0}, cv::Vec3f(0.6F, 0.6F, 0.62F)));  // robot column
    {
        // The arm reaching from the base towards the neck, holding the probe above it.
        const Eigen::Vector3d neckTop = baseFromPatient_ * Eigen::Vector3d(s.ccaLateralMm, 0.0, 40.0);
        Eigen::Isometry3d arm = Eigen::Isometry3d::Identity();
        const Eigen::Vector3d axis = neckTop;  // from the base origin
        arm.translation() = 0.5 * axis;
        arm.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitY(), axis.normalized())
                           .toRotationMatrix();
        solids.push_back(ellipsoidAt(arm, {45.0, 0.5 * axis.norm(), 45.0}, cv::Vec3f(0.6F, 0.6F, 0.62F), -1));
    }
    for (int k = 0; k < scene_.walkers; ++k) {  // people crossing at 0.8 m/s beyond the far side of the bed
        const double x = std::fmod(800.0 * tS + 1300.0 * k, 3600.0) - 1800.0;  // across and round again
        Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
        p.translation() = Eigen::Vector3d(x, 850.0 + 250.0 * k, -550.0);
        solids.push_back(ellipsoidAt(p, {220.0, 160.0, 850.0}, cv::Vec3f(0.25F, 0.3F, 0.55F), k + 1));
    }
    const double light = scene_.lightChanges ? 1.0 + 0.25 * std::sin(2.0 * kPi * tS / 7.0) : 1.0;
    const Eigen::Vector3d toLight = Eigen::Vector3d(0.3, 0.2, 1.0).normalized();

    const Eigen::Isometry3d baseFromCamera = cameraFromBase_.inverse();
    const Eigen::Vector3d origin = baseFromCamera.translation();
    std::vector<Prepared> prepared;
    prepared.reserve(solids.size());
    for (const auto& solid : solids) {
        prepared.push_back(prepare(solid, origin));
    }
    for (int v = 0; v < h; ++v) {
        auto* colour = frame_.colour.ptr<cv::Vec3b>(v);
        auto* depth = depthF_.ptr<float>(v);
        auto* id = ids_.ptr<unsigned char>(v);
        for (int u = 0; u < w; ++u) {
            const Eigen::Vector3d ray((u + 0.5 - camera_.cx) / camera_.fx,
                                      (v + 0.5 - camera_.cy) / camera_.fy, 1.0);
            const Eigen::Vector3d d = baseFromCamera.linear() * ray;  // t along it is the optical depth
            double best = 1e30;
            const Solid* hit = nullptr;
            Eigen::Vector3d normal;
            for (const auto& solid : prepared) {
                Eigen::Vector3d n;
                const double t = intersect(solid, d, n);
                if (t > 0.0 && t < best) {
                    best = t;
                    hit = solid.solid;
                    normal = n;
                }
            }
            if (hit == nullptr || best > camera_.maxDepthMm) {
                colour[u] = cv::Vec3b(0, 0, 0);
                depth[u] = 0.0F;
                id[u] = 0;
                continue;
            }
            const double shade = light * (0.35 + 0.65 * std::max(0.0, normal.dot(toLight)));
            const cv::Vec3f c = hit->albedo * static_cast<float>(255.0 * shade);
            colour[u] =
                cv::Vec3b(cv::saturate_cast<unsigned char>(c[0]), cv::saturate_cast<unsigned char>(c[1]),
                          cv::saturate_cast<unsigned char>(c[2]));
            depth[u] = static_cast<float>(best);
            id[u] = static_cast<unsigned char>(hit->person + 1);
        }
    }

    // Depth noise growing with the square of distance, flying pixels and holes at edges, random dropouts.
    std::mt19937_64 rng(s.seed * 1000003ULL + static_cast<std::uint64_t>(std::llround(tS * 1000.0)));
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int v = 0; v < h; ++v) {
        const float* clean = depthF_.ptr<float>(v);
        const float* below = depthF_.ptr<float>(std::min(h - 1, v + 1));
        auto* out = frame_.depthMm.ptr<std::uint16_t>(v);
        for (int u = 0; u < w; ++u) {
            double z = clean[u];
            const double right = clean[std::min(w - 1, u + 1)];
            const double edge = std::max(std::abs(right - z), std::abs(static_cast<double>(below[u]) - z));
            if (z <= 0.0 || uni(rng) < camera_.holeFraction) {
                out[u] = 0;
                continue;
            }
            if (edge > 40.0) {
                if (uni(rng) < 0.5) {
                    out[u] = 0;  // an edge hole
                    continue;
                }
                const double other = std::abs(right - z) > std::abs(below[u] - z) ? right : below[u];
                z += uni(rng) * (other - z);  // a flying pixel between the two surfaces
            }
            const double sigma = camera_.noiseAt1mMm * (z / 1000.0) * (z / 1000.0);
            out[u] = static_cast<std::uint16_t>(std::clamp(z + sigma * gauss(rng), 0.0, 65535.0));
        }
    }

    // Ground truth.
    frame_.persons.clear();
    for (int person = 0; person <= scene_.walkers; ++person) {
        cv::Mat mask = ids_ == person + 1;
        const cv::Rect box = cv::boundingRect(mask);
        if (box.area() == 0) {
            continue;
        }
        PersonTruth t{.id = person, .box = box};
        if (person == 0) {
            const auto project = [&](const Eigen::Vector3d& patientPoint) {
                const Eigen::Vector3d c = cameraFromBase_ * (baseFromPatient_ * motion * patientPoint);
                const cv::Point2d px(camera_.fx * c.x() / c.z() + camera_.cx,
                                     camera_.fy * c.y() / c.z() + camera_.cy);
                const int u = static_cast<int>(px.x);
                const int v = static_cast<int>(px.y);
                const bool visible =
                    u >= 0 && v >= 0 && u < w && v < h && std::abs(depthF_.at<float>(v, u) - c.z()) < 40.0;
                return visible ? px : cv::Point2d(-1.0, -1.0);
            };
            // On the body's surfaces: the face's top, and the torso's upper corners (left, right = +x, -x).
            t.nosePx = project(headCentre + Eigen::Vector3d(0.0, 30.0 * hs, 88.0));
            const Eigen::Vector3d shoulder(130.0 * g, torsoCentre.y() + 200.0 * hs,
                                           torsoCentre.z() + 29.0 * g);
            t.shouldersPx = {project(shoulder),
                             project(shoulder.cwiseProduct(Eigen::Vector3d(-1.0, 1.0, 1.0)))};
        }
        frame_.persons.push_back(t);
    }
    const double skinZ = -rNeck + std::sqrt(std::max(0.0, rNeck * rNeck - s.ccaLateralMm * s.ccaLateralMm));
    frame_.neckTargetMm = baseFromPatient_ * motion * Eigen::Vector3d(s.ccaLateralMm, 0.0, skinZ);
    double turn = 0.0;
    for (const auto& e : s.motion.events) {
        turn += tS >= e.tS ? std::abs(e.rotationDeg[1]) : 0.0;
    }
    frame_.postureOk = turn < 15.0;
    return frame_;
}

SimRgbdSource::SimRgbdSource(const Subject& subject, SceneSpec scene, CameraSpec camera, double fps)
    : scene_(subject, scene, camera), fps_(fps > 0.0 ? fps : 30.0), origin_("sim:" + subject.id) {}

devices::RgbdReadResult SimRgbdSource::next() {
    devices::RgbdReadResult r;
    r.frame.index = index_++;
    r.frame.tS = static_cast<double>(r.frame.index) / fps_;
    last_ = &scene_.render(r.frame.tS);
    r.frame.colour = last_->colour.clone();  // the frame leaves the source; the scene reuses its buffers
    r.frame.depthMm = last_->depthMm.clone();
    r.frame.origin = origin_;
    r.status = devices::ReadStatus::Ok;
    return r;
}

devices::CameraIntrinsics SimRgbdSource::intrinsics() const {
    return scene_.camera();
}

void writeTum(RgbdScene& scene, int frames, double fps, const std::string& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(fs::path(dir) / "rgb", ec);
    fs::create_directories(fs::path(dir) / "depth", ec);
    if (ec) {
        throw std::runtime_error("cannot create " + dir + ": " + ec.message());
    }
    std::ofstream rgbList(fs::path(dir) / "rgb.txt");
    std::ofstream depthList(fs::path(dir) / "depth.txt");
    std::ofstream truth(fs::path(dir) / "groundtruth.jsonl");
    rgbList << "# color images\n# file: 'sonopilot simulate rgbd'\n# timestamp filename\n";
    depthList << "# depth maps: 16-bit PNG, 5 units per mm (5000 per metre, as TUM)\n# file: 'sonopilot "
                 "simulate rgbd'\n# timestamp filename\n";
    for (int i = 0; i < frames; ++i) {
        const double t = i / fps;
        const auto& f = scene.render(t);
        std::array<char, 32> stamp{};
        std::snprintf(stamp.data(), stamp.size(), "%.6f", t);
        const std::string rgbName = std::string("rgb/") + stamp.data() + ".png";
        const std::string depthName = std::string("depth/") + stamp.data() + ".png";
        cv::Mat tumDepth;
        f.depthMm.convertTo(tumDepth, CV_16UC1, 5.0);
        if (!cv::imwrite((fs::path(dir) / rgbName).string(), f.colour) ||
            !cv::imwrite((fs::path(dir) / depthName).string(), tumDepth)) {
            throw std::runtime_error("cannot write frames into " + dir);
        }
        rgbList << stamp.data() << " " << rgbName << "\n";
        depthList << stamp.data() << " " << depthName << "\n";
        nlohmann::json persons = nlohmann::json::array();
        for (const auto& p : f.persons) {
            const auto point = [](const cv::Point2d& q) {
                return q.x < 0.0 ? nlohmann::json(nullptr)
                                 : nlohmann::json({std::round(q.x * 10) / 10, std::round(q.y * 10) / 10});
            };
            persons.push_back({{"id", p.id},
                               {"box", {p.box.x, p.box.y, p.box.width, p.box.height}},
                               {"nose_px", point(p.nosePx)},
                               {"shoulders_px", {point(p.shouldersPx[0]), point(p.shouldersPx[1])}}});
        }
        truth << nlohmann::json{{"frame", i},
                                {"t", t},
                                {"primary_id", 0},
                                {"persons", persons},
                                {"neck_target_mm",
                                 {f.neckTargetMm.x(), f.neckTargetMm.y(), f.neckTargetMm.z()}},
                                {"posture_ok", f.postureOk}}
                     .dump()
              << "\n";
    }
}

}  // namespace sonopilot::sim
