// `puppet retarget FILE.rig FILE.bvh|FILE.clip [--camera SPEC] [--single-plane]
// [--no-view-dependence] [--exact] [--json-lines]`: view-dependent retargeting (paper 3.3,
// spec 3-4) of a clip onto a rig, one frame per clip frame, seen by a camera that by default
// follows the character. --json-lines prints one JSON object per frame; without it a summary.

#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/retarget/ClipSampling.hpp>
#include <puppet/retarget/Retarget.hpp>
#include <puppet/rig/RigFile.hpp>
#include <puppet/scene/Camera.hpp>
#include <puppet/scene/CharacterModel.hpp>

#include "Command.hpp"

namespace {

using namespace puppet;

const char* limbName(const std::array<Joint, 3>& chain) {
    switch (chain[0]) {
        case Joint::LeftShoulder:
            return "left_arm";
        case Joint::RightShoulder:
            return "right_arm";
        case Joint::LeftHip:
            return "left_leg";
        default:
            return "right_leg";
    }
}

const char* groupName(retarget::Group g) {
    switch (g) {
        case retarget::Group::Trunk:
            return "trunk";
        case retarget::Group::LegDL:
            return "leg_dl";
        case retarget::Group::LegDR:
            return "leg_dr";
        case retarget::Group::ArmDL:
            return "arm_dl";
        case retarget::Group::ArmDR:
            return "arm_dr";
    }
    return "?";
}

int runRetarget(int argc, char** argv) {
    CLI::App app{"Retarget a motion clip onto a 2.5D rig, view-dependently (paper section 3.3)."};
    std::string rigPath, clipPath, cameraSpec;
    bool singlePlane = false, noViewDependence = false, exact = false, jsonLines = false;
    app.add_option("RIG", rigPath, "rig file (puppet rig)")->required();
    app.add_option("CLIP", clipPath, "motion: a .bvh file or a .clip file (puppet clip build)")
        ->required();
    app.add_option("--camera", cameraSpec,
                   "camera: yaw=DEG[,pitch=DEG][,orbit=SECONDS][,distance=M][,follow=0|1]; yaw 0 "
                   "faces the skeleton's initial front; follows the character unless follow=0");
    app.add_flag("--single-plane", singlePlane,
                 "ablation: project every limb on the character plane");
    app.add_flag("--no-view-dependence", noViewDependence,
                 "ablation: fixed frontal plane, left view, front texture, no limb swap");
    app.add_flag("--exact", exact, "test mode: no hysteresis at the view boundaries");
    app.add_flag("--json-lines", jsonLines, "print one JSON object per frame");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
    }
    auto camera = scene::parseCameraSpec(cameraSpec, /*followByDefault=*/true);
    if (!camera) {
        std::fprintf(stderr, "puppet retarget: --camera: %s\n", camera.error().message.c_str());
        return cli::kExitUsage;
    }
    rig::LoadOptions loadOptions;
    loadOptions.factorize = false;  // retargeting needs no ARAP data
    const auto rig = rig::load(rigPath, loadOptions);
    if (!rig) {
        std::fprintf(stderr, "puppet retarget: %s\n",
                     rig.error().message.c_str());  // names the file
        return cli::kExitBadInput;
    }
    const auto figure = scene::figureFromRig(*rig);
    if (!figure) {
        std::fprintf(stderr, "puppet retarget: %s: %s\n", rigPath.c_str(),
                     figure.error().message.c_str());
        return cli::kExitBadInput;
    }
    const auto clip = motion::loadMotion(clipPath);
    if (!clip) {
        return cli::report(
            "retarget",
            clip.error().code == Errc::Unsupported ? cli::kExitUsage : cli::kExitBadInput, clipPath,
            clip.error().message);
    }
    const auto binding = retarget::bindClip(*clip);
    if (!binding) {
        std::fprintf(stderr, "puppet retarget: %s: %s\n", clipPath.c_str(),
                     binding.error().message.c_str());
        return cli::kExitBadInput;
    }

    retarget::Options options;
    options.exact = exact;
    options.singlePlane = singlePlane;
    options.viewDependent = !noViewDependence;
    retarget::Retargeter retargeter(*figure, options);
    retarget::SampledPose pose;
    retarget::Frame f;
    int viewSwitches = 0, swaps = 0;
    Dir prevView = Dir::None;
    bool prevSwapped = false;
    for (std::uint32_t i = 0; i < clip->frameCount; ++i) {
        const double t = i * clip->frameTime;
        retarget::sampleOnce(*clip, *binding, t, pose);  // frame i is the clip's frame i
        const glm::dvec3 root = retargeter.predictRoot(*binding, pose.rootUnwrapped);
        const scene::Camera cam = camera->at(t, root);
        if (auto st = retargeter.step(*binding, pose.points, pose.rootUnwrapped, cam.position, f,
                                      clip->frameTime);
            !st) {
            std::fprintf(stderr, "puppet retarget: frame %u: %s\n", i, st.error().message.c_str());
            return cli::kExitBadInput;
        }
        if (i > 0) {
            viewSwitches += f.view != prevView ? 1 : 0;
            swaps += f.swapped != prevSwapped ? 1 : 0;
        }
        prevView = f.view;
        prevSwapped = f.swapped;
        if (!jsonLines) {
            continue;
        }
        const rig::View& view = rig->view(f.view);
        nlohmann::json j;
        j["frame"] = i;
        j["time"] = t;
        j["theta"] = f.theta;
        j["view"] = name(f.view);
        j["back"] = f.back;
        j["swapped"] = f.swapped;
        nlohmann::json joints = nlohmann::json::object();
        for (int k = 0; k < kJointCount; ++k) {
            const glm::dvec2 c = f.joints[static_cast<std::size_t>(k)];
            // C -> drawing px of this view (x right, y down).
            joints[std::string(name(static_cast<Joint>(k)))] = {c.x + view.rootPx.x,
                                                                view.rootPx.y - c.y};
        }
        j["joints"] = std::move(joints);
        nlohmann::json normals = nlohmann::json::object();
        for (std::size_t x = 0; x < kLimbCount; ++x) {
            const glm::dvec3 n = f.limbNormal[x];
            normals[limbName(view.limbs[x])] = {n.x, n.y, n.z};
        }
        j["normals"] = std::move(normals);
        nlohmann::json feet = nlohmann::json::object();
        for (std::size_t side = 0; side < 2; ++side) {
            const Joint foot = view.limbs[side == 0 ? 2 : 3][2];
            feet[std::string(name(foot))] = name(f.feet[side]);
        }
        j["feet"] = std::move(feet);
        j["variant"] = f.variant;
        j["root"] = {f.root.x, f.root.y, f.root.z};
        nlohmann::json order = nlohmann::json::array();
        for (const auto g : f.order.groups) {
            order.push_back(groupName(g));
        }
        j["order"] = std::move(order);
        std::puts(j.dump().c_str());
    }
    if (!jsonLines) {
        std::printf("%s on %s: %u frames, %d view switches, %d limb-mapping flips\n",
                    clipPath.c_str(), rigPath.c_str(), clip->frameCount, viewSwitches, swaps);
    }
    return cli::kExitOk;
}

const cli::Register reg{
    {"retarget", "retarget a motion clip onto a rig (a summary, or one JSON line per frame)",
     &runRetarget}};

}  // namespace
