// Video export: container choice, PNG sequences, GIF and MP4, each decoded back (GIF and MP4
// through libavformat/libavcodec's decoders).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <puppet/export/VideoWriter.hpp>
#include <puppet/testing/ScratchDir.hpp>

#ifdef PUPPET_HAVE_GIF  // GIF and MP4 come with ffmpeg; so does the decoder that checks them
extern "C" {
#include <libswscale/swscale.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
}
#endif

namespace puppet::video {
namespace {

namespace fs = std::filesystem;

puppet::testing::ScratchDir tempDir(const std::string& name) {
    return puppet::testing::ScratchDir("puppet-export-" + name);
}

// A test frame: a warm gradient with a dark square moving right by 3 px per frame; with
// `hole`, a transparent disc in the middle (premultiplied: all zero).
std::vector<std::uint8_t> frame(int w, int h, int i, bool hole = false) {
    std::vector<std::uint8_t> px(static_cast<std::size_t>(w * h * 4));
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = &px[static_cast<std::size_t>((y * w + x) * 4)];
            p[0] = static_cast<std::uint8_t>(120 + 120 * x / w);
            p[1] = static_cast<std::uint8_t>(90 + 100 * y / h);
            p[2] = 60;
            p[3] = 255;
            if (x >= 4 + 3 * i && x < 14 + 3 * i && y >= 6 && y < 16) {
                p[0] = 20;
                p[1] = 30;
                p[2] = 140;
            }
            if (hole && std::hypot(x - w / 2.0, y - h / 2.0) < h / 5.0) {
                p[0] = p[1] = p[2] = p[3] = 0;
            }
        }
    }
    return px;
}

#ifdef PUPPET_HAVE_GIF
// Decodes every frame of a video file to RGBA with libav.
std::vector<std::vector<std::uint8_t>> decodeAll(const fs::path& file, int& w, int& h) {
    std::vector<std::vector<std::uint8_t>> frames;
    AVFormatContext* fmt = nullptr;
    if (avformat_open_input(&fmt, file.string().c_str(), nullptr, nullptr) < 0) {
        ADD_FAILURE() << "libav cannot open " << file;
        return frames;
    }
    avformat_find_stream_info(fmt, nullptr);
    const int si = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    EXPECT_GE(si, 0);
    const AVCodec* codec = avcodec_find_decoder(fmt->streams[si]->codecpar->codec_id);
    AVCodecContext* ctx = avcodec_alloc_context3(codec);
    avcodec_parameters_to_context(ctx, fmt->streams[si]->codecpar);
    avcodec_open2(ctx, codec, nullptr);
    AVPacket* pkt = av_packet_alloc();
    AVFrame* f = av_frame_alloc();
    SwsContext* sws = nullptr;
    auto drain = [&] {
        while (avcodec_receive_frame(ctx, f) >= 0) {
            w = f->width;
            h = f->height;
            sws = sws_getCachedContext(sws, w, h, static_cast<AVPixelFormat>(f->format), w, h,
                                       AV_PIX_FMT_RGBA, SWS_POINT, nullptr, nullptr, nullptr);
            std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w * h * 4));
            std::uint8_t* dst[1] = {rgba.data()};
            const int stride[1] = {w * 4};
            sws_scale(sws, f->data, f->linesize, 0, h, dst, stride);
            frames.push_back(std::move(rgba));
        }
    };
    while (av_read_frame(fmt, pkt) >= 0) {
        if (pkt->stream_index == si) {
            avcodec_send_packet(ctx, pkt);
            drain();
        }
        av_packet_unref(pkt);
    }
    avcodec_send_packet(ctx, nullptr);
    drain();
    sws_freeContext(sws);
    av_frame_free(&f);
    av_packet_free(&pkt);
    avcodec_free_context(&ctx);
    avformat_close_input(&fmt);
    return frames;
}

double meanAbsDiff(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b,
                   bool alphaToo = false) {
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (i % 4 == 3 && !alphaToo) {
            continue;
        }
        sum += std::abs(int{a[i]} - int{b[i]});
        ++n;
    }
    return sum / static_cast<double>(n);
}

#endif

TEST(Export, ContainerFollowsTheName) {
    EXPECT_EQ(*containerFor("out/a.mp4"), Container::Mp4);
    EXPECT_EQ(*containerFor("A.GIF"), Container::Gif);
    EXPECT_EQ(*containerFor("frames/f-%04d.png"), Container::PngSequence);
    EXPECT_EQ(*containerFor("f%d.png"), Container::PngSequence);
    const char* bad[][2] = {{"a.png", "needs %04d"},
                            {"a.avi", "unknown output type"},
                            {"f%04d.jpg", "must end in .png"},
                            {"f%04d-%d.png", "more than one"},
                            {"f%s.png", "only %d"},
                            {"f%99d.png", "width over 12"}};
    for (const auto& b : bad) {
        auto c = containerFor(b[0]);
        ASSERT_FALSE(c) << b[0];
        EXPECT_NE(c.error().message.find(b[1]), std::string::npos) << c.error().message;
    }
    EXPECT_EQ(*sequenceName("f-%04d.png", 7), "f-0007.png");
    EXPECT_EQ(*sequenceName("100%%-%d.png", 12345), "100%-12345.png");
}

TEST(Export, PngSequenceNumbersFilesFromTheFirstFrame) {
    const auto dir = tempDir("png");
    VideoOptions o;
    o.firstNumber = 10;
    auto w = openVideo(dir / "f-%04d.png", 40, 30, o);
    ASSERT_TRUE(w) << w.error().message;
    for (int i = 0; i < 3; ++i) {
        const auto px = frame(40, 30, i);
        ASSERT_TRUE((*w)->write({px.data(), 40, 30, 160}));
    }
    ASSERT_TRUE((*w)->finish());
    EXPECT_FALSE(fs::exists(dir / "f-0009.png"));
    ASSERT_TRUE(fs::exists(dir / "f-0012.png"));
    const cv::Mat img = cv::imread((dir / "f-0011.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(img.channels(), 3) << "opaque output has no alpha channel";
    const auto px = frame(40, 30, 1);
    const cv::Vec3b c = img.at<cv::Vec3b>(10, 8);  // inside the square of frame 1
    EXPECT_EQ(c[2], px[(10 * 40 + 8) * 4 + 0]);
    EXPECT_EQ(c[0], px[(10 * 40 + 8) * 4 + 2]);
    EXPECT_FALSE(openVideo(dir / "missing" / "f%d.png", 4, 4, {})) << "no such folder";
}

TEST(Export, TransparentPngKeepsStraightAlpha) {
    const auto dir = tempDir("pnga");
    VideoOptions o;
    o.transparent = true;
    auto w = openVideo(dir / "f%d.png", 4, 1, o);
    ASSERT_TRUE(w);
    // Premultiplied (sRGB-encoded) white at alpha 128 is 188: the file says 255 at 128.
    const std::vector<std::uint8_t> px = {188, 188, 188, 128, 0,  0,  0,  0,
                                          255, 0,   0,   255, 10, 20, 30, 255};
    ASSERT_TRUE((*w)->write({px.data(), 4, 1, 16}));
    ASSERT_TRUE((*w)->finish());
    const cv::Mat img = cv::imread((dir / "f0.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(img.channels(), 4);
    const cv::Vec4b a = img.at<cv::Vec4b>(0, 0);
    EXPECT_NEAR(a[0], 255, 1);
    EXPECT_EQ(a[3], 128);
    EXPECT_EQ(img.at<cv::Vec4b>(0, 1)[3], 0);
    EXPECT_EQ(img.at<cv::Vec4b>(0, 2)[2], 255);
}

#ifdef PUPPET_HAVE_GIF
TEST(Export, GifDecodesBackToTheFramesWithAGoodPalette) {
    const auto dir = tempDir("gif");
    constexpr int W = 64, H = 48;
    auto w = openVideo(dir / "a.gif", W, H, {});
    ASSERT_TRUE(w);
    std::vector<std::vector<std::uint8_t>> sent;
    for (int i = 0; i < 6; ++i) {
        sent.push_back(frame(W, H, i));
        ASSERT_TRUE((*w)->write({sent.back().data(), W, H, W * 4}));
    }
    const auto still = sent.back();
    ASSERT_TRUE((*w)->write({still.data(), W, H, W * 4}));  // a repeat: merged into a delay
    ASSERT_TRUE((*w)->finish());
    int dw = 0, dh = 0;
    const auto got = decodeAll(dir / "a.gif", dw, dh);
    ASSERT_EQ(got.size(), 6u) << "the repeated frame lengthens the last one instead";
    EXPECT_EQ(dw, W);
    EXPECT_EQ(dh, H);
    for (std::size_t i = 0; i < got.size(); ++i) {
        EXPECT_LT(meanAbsDiff(got[i], sent[i]), 4.0) << "frame " << i;
        // The moving square is where it should be in every frame (delta frames composited).
        const std::size_t in = (10 * W + 8 + 3 * i) * 4;
        EXPECT_LT(got[i][in], 50) << "frame " << i;
        EXPECT_GT(got[i][in + 2], 110) << "frame " << i;
    }
}

TEST(Export, GifMarksTransparentPixels) {
    const auto dir = tempDir("gifa");
    constexpr int W = 40, H = 30;
    VideoOptions o;
    o.transparent = true;
    auto w = openVideo(dir / "t.gif", W, H, o);
    ASSERT_TRUE(w);
    for (int i = 0; i < 2; ++i) {
        const auto px = frame(W, H, i, true);
        ASSERT_TRUE((*w)->write({px.data(), W, H, W * 4}));
    }
    ASSERT_TRUE((*w)->finish());
    int dw = 0, dh = 0;
    const auto got = decodeAll(dir / "t.gif", dw, dh);
    ASSERT_EQ(got.size(), 2u);
    EXPECT_EQ(got[1][(15 * W + 20) * 4 + 3], 0) << "the hole is transparent";
    EXPECT_EQ(got[1][(2 * W + 38) * 4 + 3], 255);
}

TEST(Export, GifOfAPhotographicGradientHasSmallError) {
    const auto dir = tempDir("gifg");
    constexpr int W = 128, H = 64;
    std::vector<std::uint8_t> px(W * H * 4);
    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            std::uint8_t* p = &px[static_cast<std::size_t>((y * W + x) * 4)];
            p[0] = static_cast<std::uint8_t>(2 * x);
            p[1] = static_cast<std::uint8_t>(4 * y);
            p[2] = static_cast<std::uint8_t>((x * y) % 256);
            p[3] = 255;
        }
    }
    auto w = openVideo(dir / "g.gif", W, H, {});
    ASSERT_TRUE(w);
    ASSERT_TRUE((*w)->write({px.data(), W, H, W * 4}));
    ASSERT_TRUE((*w)->finish());
    int dw = 0, dh = 0;
    const auto got = decodeAll(dir / "g.gif", dw, dh);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_LT(meanAbsDiff(got[0], px), 12.0) << "255 colours for a 3-channel ramp";
}

TEST(Export, Mp4HasEveryFrameAtTheRightRate) {
    const auto dir = tempDir("mp4");
    constexpr int W = 64, H = 48;
    VideoOptions o;
    o.fps = 25;
    auto w = openVideo(dir / "a.mp4", W, H, o);
    ASSERT_TRUE(w) << w.error().message;
    std::vector<std::vector<std::uint8_t>> sent;
    for (int i = 0; i < 30; ++i) {
        sent.push_back(frame(W, H, i % 15));
        ASSERT_TRUE((*w)->write({sent.back().data(), W, H, W * 4}));
    }
    ASSERT_TRUE((*w)->finish());
    int dw = 0, dh = 0;
    const auto got = decodeAll(dir / "a.mp4", dw, dh);
    ASSERT_EQ(got.size(), 30u);
    EXPECT_EQ(dw, W);
    for (std::size_t i = 0; i < got.size(); i += 7) {
        EXPECT_LT(meanAbsDiff(got[i], sent[i]), 6.0) << "frame " << i;
    }
    AVFormatContext* fmt = nullptr;
    ASSERT_EQ(avformat_open_input(&fmt, (dir / "a.mp4").string().c_str(), nullptr, nullptr), 0);
    avformat_find_stream_info(fmt, nullptr);
    EXPECT_EQ(fmt->streams[0]->codecpar->codec_id, AV_CODEC_ID_H264);
    EXPECT_NEAR(av_q2d(fmt->streams[0]->avg_frame_rate), 25.0, 1e-6);
    avformat_close_input(&fmt);
}

// A character moving over nothing: the place it left must be clear again in the next frame,
// not keep the old picture (each frame replaces the one before).
TEST(Export, GifTransparentAnimationLeavesNoTrail) {
    const auto dir = tempDir("giftrail");
    constexpr int W = 40, H = 30;
    VideoOptions o;
    o.transparent = true;
    auto w = openVideo(dir / "m.gif", W, H, o);
    ASSERT_TRUE(w);
    for (int i = 0; i < 3; ++i) {
        std::vector<std::uint8_t> px(static_cast<std::size_t>(W * H * 4), 0);
        for (int y = 10; y < 20; ++y) {
            for (int x = 4 + 12 * i; x < 12 + 12 * i; ++x) {
                std::uint8_t* p = &px[static_cast<std::size_t>((y * W + x) * 4)];
                p[0] = 200;
                p[1] = 40;
                p[2] = 40;
                p[3] = 255;
            }
        }
        ASSERT_TRUE((*w)->write({px.data(), W, H, W * 4}));
    }
    ASSERT_TRUE((*w)->finish());
    int dw = 0, dh = 0;
    const auto got = decodeAll(dir / "m.gif", dw, dh);
    ASSERT_EQ(got.size(), 3u);
    for (std::size_t i = 0; i < got.size(); ++i) {
        const int x = 8 + 12 * static_cast<int>(i);
        const auto at = [&](int px, int py, int c) {
            return got[i][static_cast<std::size_t>((py * W + px) * 4 + c)];
        };
        EXPECT_EQ(at(x, 15, 3), 255) << "frame " << i << ": the square is there";
        EXPECT_GT(at(x, 15, 0), 150) << "frame " << i << ": and red";
        if (i > 0) {
            EXPECT_EQ(at(x - 12, 15, 3), 0) << "frame " << i << ": where it was is clear";
        }
        EXPECT_EQ(at(2, 2, 3), 0) << "frame " << i;
    }
}

#else
TEST(Export, WithoutFfmpegGifAndMp4AreRefusedClearly) {
    const auto dir = tempDir("noav");
    for (const char* name : {"a.gif", "a.mp4"}) {
        auto w = openVideo(dir / name, 64, 48, {});
        ASSERT_FALSE(w) << name;
        EXPECT_EQ(w.error().code, Errc::Unsupported) << name;
        EXPECT_NE(w.error().message.find("PNG sequence"), std::string::npos) << name;
    }
}
#endif

TEST(Export, AFolderThatIsNotThereIsRefusedWithoutACrash) {
    // Opening fails half-way (the muxer exists, the file cannot be made): the writer must
    // clean up without finishing a video it never started.
    const auto dir = tempDir("nofolder");
    for (const char* name : {"a.mp4", "a.gif", "f%d.png"}) {
        auto w = openVideo(dir / "missing" / name, 64, 48, {});
        ASSERT_FALSE(w) << name;
        EXPECT_NE(w.error().message.find("missing"), std::string::npos)
            << name << ": " << w.error().message;
    }
}

TEST(Export, RefusesWhatAContainerCannotHold) {
    const auto dir = tempDir("bad");
    auto odd = openVideo(dir / "a.mp4", 63, 48, {});
#ifdef PUPPET_HAVE_MP4
    ASSERT_FALSE(odd);
    EXPECT_NE(odd.error().message.find("even"), std::string::npos) << odd.error().message;
#endif
    VideoOptions o;
    o.transparent = true;
    auto alpha = openVideo(dir / "a.mp4", 64, 48, o);
    ASSERT_FALSE(alpha);
    EXPECT_NE(alpha.error().message.find("transparency"), std::string::npos);
    EXPECT_FALSE(openVideo(dir / "a.gif", 0, 48, {}));
    o = {};
    o.fps = 0;
    EXPECT_FALSE(openVideo(dir / "a.gif", 8, 8, o));
#ifdef PUPPET_HAVE_GIF
    o = {};
    o.maxGifBytes = 8 * 8 * 4 * 2;
    auto small = openVideo(dir / "s.gif", 8, 8, o);
    ASSERT_TRUE(small);
    const auto px0 = frame(8, 8, 0), px1 = frame(8, 8, 1), px2 = frame(8, 8, 2);
    EXPECT_TRUE((*small)->write({px0.data(), 8, 8, 32}));
    EXPECT_TRUE((*small)->write({px1.data(), 8, 8, 32}));
    auto third = (*small)->write({px2.data(), 8, 8, 32});
    ASSERT_FALSE(third);
    EXPECT_EQ(third.error().code, Errc::TooLarge);
    EXPECT_FALSE((*small)->write({px0.data(), 7, 8, 28})) << "size change";
    o.frameCount = 3;  // known in advance: refused before a frame is rendered
    auto tooMany = openVideo(dir / "t.gif", 8, 8, o);
    ASSERT_FALSE(tooMany);
    EXPECT_EQ(tooMany.error().code, Errc::TooLarge);
    EXPECT_NE(tooMany.error().message.find("at most 2"), std::string::npos)
        << tooMany.error().message;
    o.frameCount = 2;
    EXPECT_TRUE(openVideo(dir / "t.gif", 8, 8, o));
#endif
}

#ifdef PUPPET_HAVE_GIF
TEST(Export, AnUnfinishedVideoLeavesThePreviousFile) {
    // An interrupted or failed render must not cost the video that was there.
    const auto dir = tempDir("replace");
    std::vector<const char*> names{"a.gif"};
#ifdef PUPPET_HAVE_MP4
    names.push_back("a.mp4");
#endif
    for (const char* name : names) {
        {
            std::ofstream old(dir / name, std::ios::binary);
            old << "the previous video";
        }
        const auto px0 = frame(64, 48, 0), px1 = frame(64, 48, 1);
        {
            auto w = openVideo(dir / name, 64, 48, {});
            ASSERT_TRUE(w) << name << ": " << w.error().message;
            ASSERT_TRUE((*w)->write({px0.data(), 64, 48, 256}));
            EXPECT_EQ(std::filesystem::file_size(dir / name), 18u) << name << ": untouched";
        }  // dropped without finish()
        EXPECT_EQ(std::filesystem::file_size(dir / name), 18u) << name;
        auto w = openVideo(dir / name, 64, 48, {});
        ASSERT_TRUE(w);
        ASSERT_TRUE((*w)->write({px0.data(), 64, 48, 256}));
        ASSERT_TRUE((*w)->write({px1.data(), 64, 48, 256}));
        ASSERT_TRUE((*w)->finish());
        int fw = 0, fh = 0;
        EXPECT_EQ(decodeAll(dir / name, fw, fh).size(), 2u) << name << ": replaced once finished";
    }
    std::size_t files = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) {
        ++files;
    }
    EXPECT_EQ(files, names.size()) << "no temporary file is left";
}
#endif

}  // namespace
}  // namespace puppet::video
