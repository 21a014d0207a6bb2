// The `ndi` HAL instance against ndi-sim (a separate process on 127.0.0.1):
// poses against the scripted motion of docs/ndi.md (the oracle is written
// here from the document, not taken from ndi-sim), frame numbers, handles in
// load order, CRC errors, ERROR replies, a dropped connection, missing and
// out-of-volume tools, TSTOP at close, the ground-truth backend fed with
// datagrams this test sends.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern "C" {
#include "hal.h"
#include "ndi.h"
}

namespace {

std::string exe_dir()
{
    char buf[4096];
    ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
    if (n <= 0)
        return ".";
    buf[n] = '\0';
    std::string s(buf);
    return s.substr(0, s.rfind('/'));
}

// ndi-sim in the background; the port from its --ready file.
struct Sim {
    pid_t pid = -1;
    int port = 0;
    std::string dir, log;
    explicit Sim(std::vector<std::string> args)
    {
        char tmpl[] = "/tmp/ndi_test_XXXXXX";
        dir = mkdtemp(tmpl);
        std::string ready = dir + "/ready";
        log = dir + "/sim.log";
        std::vector<std::string> argv = { exe_dir() + "/ndi-sim", "--port", "0", "--ready", ready, "-v" };
        argv.insert(argv.end(), args.begin(), args.end());
        pid = fork();
        if (pid == 0) {
            int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            dup2(fd, 2);
            std::vector<char *> av;
            for (auto &a : argv)
                av.push_back(const_cast<char *>(a.c_str()));
            av.push_back(nullptr);
            execv(av[0], av.data());
            _exit(127);
        }
        for (int i = 0; i < 500 && port == 0; i++) {
            std::ifstream f(ready);
            if (!(f >> port))
                port = 0;
            if (!port)
                std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    }
    void stop()
    {
        if (pid > 0) {
            kill(pid, SIGTERM);
            waitpid(pid, nullptr, 0);
            pid = -1;
        }
    }
    ~Sim()
    {
        stop();
        unlink((dir + "/ready").c_str());
        unlink(log.c_str());
        rmdir(dir.c_str());
    }
    std::string addr() const { return "127.0.0.1:" + std::to_string(port); }
    std::string log_text() const
    {
        std::ifstream f(log);
        std::stringstream ss;
        ss << f.rdbuf();
        return ss.str();
    }
};

hal_instance *ndi()
{
    hal_instance *h = hal_find("ndi");
    EXPECT_NE(h, nullptr);
    return h;
}

int open_ndi(const std::string &addr)
{
    hal_options o;
    hal_options_default(&o);
    o.nav_addr = addr.c_str();
    o.nav_rate_hz = 60;
    return hal_open(ndi(), &o);
}

// Frames read for `seconds`, polling as a 500 Hz cycle would.
std::vector<hal_nav_frame> collect(double seconds)
{
    std::vector<hal_nav_frame> out;
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
        hal_nav_frame f;
        int rc = hal_nav_read(ndi(), &f);
        if (rc == HAL_OK)
            out.push_back(f);
        else
            EXPECT_EQ(rc, HAL_ENODATA);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return out;
}

ndi_stats stats();

// Frames read until done(frames, stats) holds or max_s passed (a loaded
// machine runs the reader and ndi-sim late: wait for events, not for time).
template <class F> std::vector<hal_nav_frame> collect_until(F done, double max_s)
{
    std::vector<hal_nav_frame> out;
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(max_s);
    while (std::chrono::steady_clock::now() < end) {
        auto more = collect(0.05);
        out.insert(out.end(), more.begin(), more.end());
        if (done(out, stats()))
            break;
    }
    return out;
}

// docs/ndi.md, "The scripted motion": body b at time t, p in mm.
void script(int b, double t, double p[3], double q[4])
{
    const double w = 2 * M_PI;
    if (b == 0) {
        double a = 0.3 * std::sin(w * 0.1 * t);
        double pp[3] = { 50 * std::cos(w * 0.2 * t), 50 * std::sin(w * 0.2 * t), -1500 };
        double qq[4] = { std::cos(a / 2), 0, 0, std::sin(a / 2) };
        std::memcpy(p, pp, sizeof(pp));
        std::memcpy(q, qq, sizeof(qq));
    } else if (b == 1) {
        double pp[3] = { 100, -50 + 5 * std::sin(w * 0.2 * t), -1400 };
        double qq[4] = { std::cos(M_PI / 12), std::sin(M_PI / 12), 0, 0 };
        std::memcpy(p, pp, sizeof(pp));
        std::memcpy(q, qq, sizeof(qq));
    } else {
        double a = 0.5 * std::sin(w * 0.5 * t);
        double pp[3] = { -100 + 30 * std::sin(w * 0.5 * t), 50, -1300 };
        double qq[4] = { std::cos(a / 2), 0, std::sin(a / 2), 0 };
        std::memcpy(p, pp, sizeof(pp));
        std::memcpy(q, qq, sizeof(qq));
    }
}

// Checks body `body` of f against the script of `tool`; returns the squared
// 3D position error [mm^2].
double check_pose(const hal_nav_frame &f, int body, int tool, double max_mm)
{
    const hal_nav_body &b = f.body[body];
    EXPECT_TRUE(b.valid);
    EXPECT_EQ(b.status & HAL_NAV_B_VALID, (uint32_t)HAL_NAV_B_VALID);
    double t = (f.frame_number - 1) / 60.0, p[3], q[4];
    script(tool, t, p, q);
    double e2 = 0;
    for (int i = 0; i < 3; i++) {
        double e = b.p[i] * 1e3 - p[i];
        EXPECT_LT(std::fabs(e), max_mm) << "frame " << f.frame_number << " body " << body << " axis " << i;
        e2 += e * e;
    }
    for (int i = 0; i < 4; i++)
        EXPECT_NEAR(b.q[i], q[i], 1e-5) << "frame " << f.frame_number << " body " << body;
    return e2;
}

ndi_stats stats()
{
    ndi_stats s;
    EXPECT_EQ(ndi_hal_stats(ndi(), &s), HAL_OK);
    return s;
}

} // namespace

TEST(NdiHal, PosesFollowTheScriptWithinTheNoise)
{
    Sim sim({ "--tools", "robot,patient,pointer", "--noise-mm", "0.25" });
    ASSERT_GT(sim.port, 0);
    ASSERT_EQ(open_ndi(sim.addr()), HAL_OK);
    auto frames = collect_until([](const std::vector<hal_nav_frame> &f, const ndi_stats &) { return f.size() >= 90; },
                                10.0);
    ndi_stats st = stats();
    hal_close(ndi());
    ASSERT_GE(frames.size(), 90u); // 60 Hz: 1.5 s on a quiet machine
    double e2 = 0;
    size_t n = 0, gaps = 0, unread = frames[0].seq - 1;
    for (size_t k = 0; k < frames.size(); k++) {
        const hal_nav_frame &f = frames[k];
        ASSERT_EQ(f.n_bodies, 3u);
        if (k > 0) {
            EXPECT_GT(f.frame_number, frames[k - 1].frame_number);
            EXPECT_GT(f.seq, frames[k - 1].seq);
            // this reader slept through a frame now and then (a loaded machine)
            unread += f.seq - frames[k - 1].seq - 1;
            // frame numbers the instance skipped: the camera's frames it did not poll in time
            gaps += (f.frame_number - frames[k - 1].frame_number) - (f.seq - frames[k - 1].seq);
            EXPECT_GT(f.stamp_ns, frames[k - 1].stamp_ns);
        }
        for (int b = 0; b < 3; b++) {
            EXPECT_EQ(f.body[b].handle, 0x0A + b); // handles in load order
            // 5 sigma of the per-axis noise (0.25 / sqrt 3 mm) plus float rounding
            e2 += check_pose(f, b, b, 5 * 0.25 / std::sqrt(3.0) + 0.01);
            EXPECT_NEAR(f.body[b].rms, 0.25e-3, 1e-9);
            n++;
        }
    }
    double rms = std::sqrt(e2 / n);
    EXPECT_GT(rms, 0.18); // the noise is there: 3D RMS 0.25 mm
    EXPECT_LT(rms, 0.32);
    // polled at twice the camera rate, the instance takes most camera frames
    // (bounds loose enough for a machine loaded by parallel builds)
    EXPECT_LE(gaps, frames.size() / 2);
    EXPECT_GE(st.frames, frames.size() + unread);
    EXPECT_LE(st.frames, frames.size() + unread + 1); // + one published after the last read
    EXPECT_EQ(st.crc_errors, 0u);
    EXPECT_EQ(st.error_replies, 0u);
    EXPECT_EQ(st.connects, 1u);
    // hal_close sent TSTOP
    EXPECT_NE(sim.log_text().find("> TSTOP:"), std::string::npos);
}

TEST(NdiHal, HandlesMapToBodiesInLoadOrderNamedByTools)
{
    // the first loaded tool (body ROBOT) is called "patient" in ndi-sim
    Sim sim({ "--tools", "patient,robot,pointer", "--noise-mm", "0" });
    ASSERT_EQ(open_ndi(sim.addr()), HAL_OK);
    auto frames = collect(0.3);
    hal_close(ndi());
    ASSERT_GT(frames.size(), 5u);
    for (auto &f : frames) {
        check_pose(f, 0, 1, 0.01);
        check_pose(f, 1, 0, 0.01);
        check_pose(f, 2, 2, 0.01);
    }
}

TEST(NdiHal, CrcErrorsAreCountedAndTheFramesDropped)
{
    // every 4th BX reply has a byte of its body changed (its CRC kept): a
    // frame taken despite the CRC would be off the script
    Sim sim({ "--tools", "robot,patient,pointer", "--noise-mm", "0", "--bad-crc-every", "4" });
    ASSERT_EQ(open_ndi(sim.addr()), HAL_OK);
    auto frames = collect_until(
        [](const std::vector<hal_nav_frame> &f, const ndi_stats &st) { return f.size() >= 40 && st.crc_errors >= 15; },
        10.0);
    ndi_stats st = stats();
    hal_close(ndi());
    ASSERT_GE(frames.size(), 40u);
    for (auto &f : frames)
        for (int b = 0; b < 3; b++)
            check_pose(f, b, b, 0.01);
    EXPECT_GE(st.crc_errors, 15u);
    uint64_t all = st.bx_replies + st.crc_errors + st.malformed;
    EXPECT_NEAR((double)st.crc_errors / (double)all, 0.25, 0.05);
    EXPECT_EQ(st.connects, 1u); // a CRC error is no reason to reconnect
}

TEST(NdiHal, ReconnectsAfterADroppedConnection)
{
    Sim sim({ "--tools", "robot,patient,pointer", "--drop-after", "40" });
    ASSERT_EQ(open_ndi(sim.addr()), HAL_OK);
    uint64_t at_reconnect = 0;
    auto frames = collect_until(
        [&](const std::vector<hal_nav_frame> &f, const ndi_stats &st) {
            if (st.connects >= 2 && !at_reconnect)
                at_reconnect = f.size();
            return at_reconnect && f.size() >= at_reconnect + 20;
        },
        15.0);
    ndi_stats st = stats();
    hal_close(ndi());
    EXPECT_EQ(st.disconnects, 1u);
    EXPECT_EQ(st.connects, 2u);
    // frames stopped (a gap of more than one frame period) and came back
    double longest = 0;
    for (size_t k = 1; k < frames.size(); k++)
        longest = std::max(longest, (double)(frames[k].stamp_ns - frames[k - 1].stamp_ns) * 1e-9);
    EXPECT_GT(longest, 0.1); // the reconnect waits 250 ms
    ASSERT_GT(frames.size(), 20u);
    EXPECT_GT(frames.back().frame_number, frames[frames.size() / 2].frame_number);
    for (size_t k = 1; k < frames.size(); k++)
        EXPECT_GT(frames[k].seq, frames[k - 1].seq); // no frame handed out twice
}

TEST(NdiHal, MissingAndOutOfVolumeToolsAreReported)
{
    Sim sim({ "--tools", "robot,patient,pointer", "--missing", "pointer", "--out-of-volume", "patient" });
    ASSERT_EQ(open_ndi(sim.addr()), HAL_OK);
    auto frames = collect(0.3);
    hal_close(ndi());
    ASSERT_GT(frames.size(), 5u);
    for (auto &f : frames) {
        check_pose(f, 0, 0, 1.0);
        EXPECT_FALSE(f.body[1].valid);
        EXPECT_EQ(f.body[1].status, (uint32_t)(HAL_NAV_B_MISSING | HAL_NAV_B_OUT_OF_VOLUME));
        EXPECT_FALSE(f.body[2].valid);
        EXPECT_EQ(f.body[2].status, (uint32_t)HAL_NAV_B_MISSING);
        EXPECT_EQ(f.body[2].handle, 0x0C);
    }
}

TEST(NdiHal, ErrorRepliesAreReportedByCode)
{
    {
        Sim sim({ "--tools", "robot,patient,pointer", "--fail", "TSTART" });
        EXPECT_EQ(open_ndi(sim.addr()), HAL_EIO);
        ndi_stats st = stats();
        EXPECT_EQ(st.last_error, 0x12);
        EXPECT_GE(st.error_replies, 1u);
        EXPECT_NE(std::string(st.last_error_text).find("TSTART: ERROR12"), std::string::npos)
            << st.last_error_text;
    }
    {
        Sim sim({ "--tools", "robot,patient,pointer", "--bx-error-every", "5" });
        ASSERT_EQ(open_ndi(sim.addr()), HAL_OK);
        auto frames = collect_until(
            [](const std::vector<hal_nav_frame> &f, const ndi_stats &st) {
                return f.size() >= 40 && st.error_replies >= 5;
            },
            15.0);
        ndi_stats st = stats();
        hal_close(ndi());
        EXPECT_GE(frames.size(), 40u); // the frames go on
        EXPECT_GE(st.error_replies, 2u);
        EXPECT_NEAR((double)st.error_replies / (double)(st.error_replies + st.bx_replies), 0.2, 0.05);
        EXPECT_EQ(st.last_error, 0x0C);
        EXPECT_EQ(st.connects, 1u);
    }
}

TEST(NdiHal, NoTrackerFailsTheOpen)
{
    int s = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(bind(s, (sockaddr *)&a, sizeof(a)), 0);
    socklen_t al = sizeof(a);
    getsockname(s, (sockaddr *)&a, &al);
    close(s); // nobody listens there now
    EXPECT_EQ(open_ndi("127.0.0.1:" + std::to_string(ntohs(a.sin_port))), HAL_EIO);
    hal_nav_frame f;
    EXPECT_EQ(hal_nav_read(ndi(), &f), HAL_ESTATE);
    EXPECT_EQ(open_ndi("no-port-here:"), HAL_EINVAL);
}

namespace {

void put_le(std::vector<uint8_t> &v, uint64_t x, int n)
{
    for (int i = 0; i < n; i++)
        v.push_back((uint8_t)(x >> (8 * i)));
}
void put_d(std::vector<uint8_t> &v, double d)
{
    uint64_t u;
    std::memcpy(&u, &d, 8);
    put_le(v, u, 8);
}

} // namespace

TEST(NdiHal, GroundTruthBackendReportsTheDatagramsPoses)
{
    int us = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(bind(us, (sockaddr *)&a, sizeof(a)), 0);
    socklen_t al = sizeof(a);
    getsockname(us, (sockaddr *)&a, &al);
    close(us);
    std::string truth = "127.0.0.1:" + std::to_string(ntohs(a.sin_port));
    Sim sim({ "--tools", "robot,patient", "--backend", "mujoco", "--truth-udp", truth, "--noise-mm", "0" });
    ASSERT_GT(sim.port, 0);
    hal_options o;
    hal_options_default(&o);
    std::string addr = sim.addr();
    o.nav_addr = addr.c_str();
    o.nav_rate_hz = 60;
    ASSERT_EQ(hal_open(ndi(), &o), HAL_OK);

    std::vector<hal_nav_frame> frames;
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    const double qr[4] = { 0.5, 0.5, -0.5, 0.5 };
    for (int k = 0; k < 30; k++) {
        std::vector<uint8_t> d;
        put_le(d, 0x5442524D, 4);
        put_le(d, 1, 2);
        put_le(d, 2, 2);
        put_le(d, (uint64_t)k * 16666667u, 8);
        for (uint32_t idx = 0; idx < 2; idx++) {
            put_le(d, idx, 4);
            put_le(d, idx == 0 || k % 2 == 0, 4); // the patient seen every other frame
            put_d(d, 0.1 * idx + 0.001 * k);
            put_d(d, -0.2);
            put_d(d, -1.5 + idx * 0.1);
            for (double x : qr)
                put_d(d, x);
        }
        sendto(fd, d.data(), d.size(), 0, (sockaddr *)&a, sizeof(a));
        auto more = collect(0.017);
        frames.insert(frames.end(), more.begin(), more.end());
    }
    close(fd);
    auto more = collect(0.1);
    frames.insert(frames.end(), more.begin(), more.end());
    hal_close(ndi());
    ASSERT_FALSE(frames.empty());
    const hal_nav_frame &f = frames.back();
    EXPECT_EQ(f.frame_number, 30u);
    EXPECT_EQ(f.n_bodies, 3u); // stubs for robot, patient, pointer; ndi-sim named two
    int k = 29;
    ASSERT_TRUE(f.body[0].valid);
    EXPECT_NEAR(f.body[0].p[0], 0.001 * k, 1e-6); // float mm on the wire: 1e-4 mm
    EXPECT_NEAR(f.body[0].p[1], -0.2, 1e-6);
    EXPECT_NEAR(f.body[0].p[2], -1.5, 1e-6);
    for (int i = 0; i < 4; i++)
        EXPECT_NEAR(f.body[0].q[i], qr[i], 1e-6);
    EXPECT_FALSE(f.body[1].valid); // frame 30 (k = 29): the patient not seen
    EXPECT_EQ(f.body[1].status, (uint32_t)HAL_NAV_B_MISSING);
    EXPECT_EQ(f.body[2].status, (uint32_t)HAL_NAV_B_MISSING); // no tool of that name in ndi-sim
    // an earlier frame with the patient
    bool seen = false;
    for (auto &g : frames)
        if (g.body[1].valid) {
            seen = true;
            EXPECT_NEAR(g.body[1].p[0], 0.1 + 0.001 * (g.frame_number - 1), 1e-6);
        }
    EXPECT_TRUE(seen);
}

TEST(NdiHal, LatencyDelaysTheFrames)
{
    // a frame taken at k / 60 s is reported from k / 60 + 0.3 s on: the
    // newest frame number never runs ahead of (elapsed - 0.3) * 60 + 1,
    // elapsed counted from before ndi-sim started (its clock starts later)
    auto t0 = std::chrono::steady_clock::now();
    Sim sim({ "--tools", "robot,patient,pointer", "--latency-ms", "300", "--noise-mm", "0" });
    ASSERT_EQ(open_ndi(sim.addr()), HAL_OK);
    auto frames = collect_until([](const std::vector<hal_nav_frame> &f, const ndi_stats &) { return f.size() >= 20; },
                                10.0);
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    hal_close(ndi());
    ASSERT_GE(frames.size(), 20u);
    uint32_t last = frames.back().frame_number;
    EXPECT_LE(last, (elapsed - 0.3) * 60 + 1);
    EXPECT_GE(last, (elapsed - 0.3 - 1.0) * 60); // ndi-sim's start and the reads lag < 1 s
    for (auto &f : frames)
        check_pose(f, 0, 0, 0.01); // still the pose of the frame's capture time
}
