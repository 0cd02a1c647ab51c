// Device backends: the image-folder source, the SocketCAN transport over a socketpair with real can_frame
// bytes, SDL joysticks through SDL's own virtual joystick, and the self-check.

#include <QTemporaryDir>
#include <QtTest>
#include <array>
#include <fstream>
#include <span>
#include <vector>

#include <SDL.h>
#include <sys/socket.h>
#include <unistd.h>
#include <opencv2/imgcodecs.hpp>

#include "sonopilot/core/errors.hpp"
#include "sonopilot/devices/image_folder_source.hpp"
#include "sonopilot/devices/sdl_joystick.hpp"
#include "sonopilot/devices/self_check.hpp"
#include "sonopilot/devices/socketcan.hpp"

using namespace sonopilot;
using namespace sonopilot::devices;

Q_DECLARE_METATYPE(cv::Mat)

namespace {

std::pair<SocketCanTransport, SocketCanTransport> transportPair() {
    std::array<int, 2> fds{};
    if (::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds.data()) != 0) {
        qFatal("socketpair failed");
    }
    return {SocketCanTransport(UniqueFd(fds[0]), "pair-a"), SocketCanTransport(UniqueFd(fds[1]), "pair-b")};
}

}  // namespace

class TestDevices : public QObject {
    Q_OBJECT

private slots:
    void toGrey8_data() {
        QTest::addColumn<cv::Mat>("image");
        QTest::addColumn<bool>("converts");
        QTest::addColumn<int>("expectedPixel");
        QTest::newRow("8-bit grey") << cv::Mat(4, 5, CV_8UC1, cv::Scalar(77)) << true << 77;
        QTest::newRow("8-bit BGR") << cv::Mat(4, 5, CV_8UC3, cv::Scalar(100, 100, 100)) << true << 100;
        QTest::newRow("8-bit BGRA") << cv::Mat(4, 5, CV_8UC4, cv::Scalar(50, 50, 50, 255)) << true << 50;
        QTest::newRow("16-bit grey") << cv::Mat(4, 5, CV_16UC1, cv::Scalar(65535)) << true << 255;
        QTest::newRow("float") << cv::Mat(4, 5, CV_32FC1, cv::Scalar(0.5)) << false << 0;
        QTest::newRow("two channels") << cv::Mat(4, 5, CV_8UC2, cv::Scalar(1, 2)) << false << 0;
        QTest::newRow("empty") << cv::Mat() << false << 0;
    }
    void toGrey8() {
        QFETCH(cv::Mat, image);
        QFETCH(bool, converts);
        QFETCH(int, expectedPixel);
        const cv::Mat grey = devices::toGrey8(image);
        QCOMPARE(!grey.empty(), converts);
        if (converts) {
            QCOMPARE(grey.type(), CV_8UC1);
            QCOMPARE(grey.size(), image.size());
            QCOMPARE(static_cast<int>(grey.at<unsigned char>(2, 3)), expectedPixel);
        }
    }

    void folderSourceReplaysInOrderAndSkipsCorruptFiles() {
        QTemporaryDir dir;
        const std::string root = dir.path().toStdString();
        QVERIFY(cv::imwrite(root + "/a.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(10))));
        QVERIFY(cv::imwrite(root + "/b.png", cv::Mat(48, 64, CV_16UC1, cv::Scalar(257 * 20))));
        std::ofstream(root + "/c.png") << "this is not a PNG";
        QVERIFY(cv::imwrite(root + "/d.png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(30, 30, 30))));
        std::ofstream(root + "/notes.txt") << "ignored";

        ImageFolderSource source(root, false);
        QCOMPARE(source.size(), 4U);
        const int expected[] = {10, 20, -1, 30};
        for (std::uint64_t i = 0; i < 4; ++i) {
            const auto r = source.next();
            QCOMPARE(r.frame.index, i);
            if (expected[i] < 0) {
                QCOMPARE(r.status, ReadStatus::Corrupt);
                QVERIFY(r.error.find("c.png") != std::string::npos);
                QVERIFY(r.frame.grey.empty());
            } else {
                QCOMPARE(r.status, ReadStatus::Ok);
                QCOMPARE(r.frame.grey.type(), CV_8UC1);
                QCOMPARE(static_cast<int>(r.frame.grey.at<unsigned char>(0, 0)), expected[i]);
            }
        }
        QCOMPARE(source.next().status, ReadStatus::EndOfStream);
        QCOMPARE(source.next().status, ReadStatus::EndOfStream);
    }

    void folderSourceLoops() {
        QTemporaryDir dir;
        const std::string root = dir.path().toStdString();
        QVERIFY(cv::imwrite(root + "/only.png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(1))));
        ImageFolderSource source(root, true);
        for (std::uint64_t i = 0; i < 5; ++i) {
            const auto r = source.next();
            QCOMPARE(r.status, ReadStatus::Ok);
            QCOMPARE(r.frame.index, i);
        }
    }

    void folderSourceRejectsBadFolders_data() {
        QTest::addColumn<QString>("sub");
        QTest::addColumn<QString>("message");
        QTest::newRow("missing") << "does-not-exist"
                                 << "not a readable directory";
        QTest::newRow("no images") << "empty"
                                   << "no image files";
    }
    void folderSourceRejectsBadFolders() {
        QFETCH(QString, sub);
        QFETCH(QString, message);
        QTemporaryDir dir;
        QDir(dir.path()).mkdir("empty");
        const std::string path = (dir.path() + "/" + sub).toStdString();
        try {
            ImageFolderSource source(path, false);
            QFAIL("accepted");
        } catch (const DeviceError& e) {
            QVERIFY2(QString(e.what()).contains(message), e.what());
            QVERIFY2(QString(e.what()).contains(QString::fromStdString(path)), e.what());
        }
        const auto status = ImageFolderSource::probe(path);
        QCOMPARE(status.state, DeviceState::Unavailable);
        QVERIFY(QString::fromStdString(status.detail).contains(message));
    }

    void folderProbe() {
        QCOMPARE(ImageFolderSource::probe("").state, DeviceState::NotConfigured);
        QTemporaryDir dir;
        QVERIFY(cv::imwrite(dir.path().toStdString() + "/x.png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(1))));
        const auto status = ImageFolderSource::probe(dir.path().toStdString());
        QCOMPARE(status.state, DeviceState::Ready);
        QVERIFY(status.detail.find("1 frames") != std::string::npos);
    }

    void socketCanOpenNamesInterfaceAndOsError() {
        const std::string name = "sonopilot-no0";
        try {
            (void)SocketCanTransport::open(name);
            QFAIL("opened an interface that does not exist");
        } catch (const DeviceError& e) {
            const QString what = e.what();
            QVERIFY2(what.startsWith(QString::fromStdString(name) + ":"), e.what());
            QVERIFY2(what.contains("errno"), e.what());  // EAFNOSUPPORT here, ENODEV where the kernel has CAN
        }
        const auto status = SocketCanTransport::probe(name);
        QCOMPARE(status.state, DeviceState::Unavailable);
        QCOMPARE(status.role, std::string("robot"));
    }

    void socketCanFramesCrossASocketpair() {
        auto [a, b] = transportPair();
        can_frame out{};
        out.can_id = 0x181;  // TPDO1 of node 1
        out.len = 6;
        const unsigned char payload[] = {0x37, 0x06, 0x10, 0x27, 0x00, 0x00};
        std::memcpy(out.data, payload, sizeof(payload));
        QCOMPARE(a.send(out), CanIoStatus::Ok);
        can_frame in{};
        QCOMPARE(b.receive(in, std::chrono::milliseconds(100)), CanIoStatus::Ok);
        QCOMPARE(std::memcmp(&in, &out, sizeof(can_frame)), 0);  // the 16 bytes, as sent
    }

    void socketCanBatchesKeepOrder_data() {
        QTest::addColumn<int>("frames");
        QTest::newRow("one") << 1;
        QTest::newRow("a control cycle") << 7;
        QTest::newRow("one batch") << static_cast<int>(SocketCanTransport::kBatch);
        QTest::newRow("past a batch") << static_cast<int>(SocketCanTransport::kBatch) + 1;
        QTest::newRow("several batches") << 40;
    }
    void socketCanBatchesKeepOrder() {
        QFETCH(int, frames);
        auto [a, b] = transportPair();
        std::vector<can_frame> out(static_cast<std::size_t>(frames));
        for (int i = 0; i < frames; ++i) {
            can_frame& f = out[static_cast<std::size_t>(i)];
            f.can_id = 0x200U + static_cast<canid_t>(i);
            f.len = 1;
            f.data[0] = static_cast<std::uint8_t>(i);
        }
        const auto sent = a.send(std::span<const can_frame>(out));
        QCOMPARE(sent.status, CanIoStatus::Ok);
        QCOMPARE(sent.sent, out.size());
        can_frame in{};
        for (int i = 0; i < frames; ++i) {
            QCOMPARE(b.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
            QCOMPARE(in.can_id, 0x200U + static_cast<canid_t>(i));
            QCOMPARE(static_cast<int>(in.data[0]), i);
        }
        QCOMPARE(b.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Timeout);
    }

    // The drain of a cycle: one read takes what is queued; a frame sent after it is the next drain's.
    void socketCanDrainsWhatIsQueuedOnce() {
        auto [a, b] = transportPair();
        const auto sendId = [&a](canid_t id) {
            can_frame f{};
            f.can_id = id;
            return a.send(f) == CanIoStatus::Ok;
        };
        QVERIFY(sendId(0x181) && sendId(0x182));
        can_frame in{};
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x181});
        QVERIFY(sendId(0x183));  // arrives during the drain
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x182});
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Timeout);  // the batch emptied the queue: this drain ends
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Ok);       // the next drain reads it
        QCOMPARE(in.can_id, canid_t{0x183});
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Timeout);
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Timeout);  // nothing queued: a read that finds nothing
        // A full batch may not have emptied the queue: the drain reads on.
        for (int i = 0; i < static_cast<int>(SocketCanTransport::kBatch) + 3; ++i) {
            QVERIFY(sendId(0x200U + static_cast<canid_t>(i)));
        }
        int drained = 0;
        while (b.receiveQueued(in) == CanIoStatus::Ok) {
            QCOMPARE(in.can_id, 0x200U + static_cast<canid_t>(drained));
            ++drained;
        }
        QCOMPARE(drained, static_cast<int>(SocketCanTransport::kBatch) + 3);
        // And receive() still reads the socket itself.
        QVERIFY(sendId(0x184));
        QCOMPARE(b.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x184});
    }

    void socketCanBatchMarksTheMalformedMessageInPlace() {
        std::array<int, 2> fds{};
        QCOMPARE(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds.data()), 0);
        SocketCanTransport transport{UniqueFd(fds[0]), "pair"};
        UniqueFd peer{fds[1]};
        // All queued before the first receive, so that one read takes them together.
        const auto sendFrame = [&](canid_t id) {
            can_frame f{};
            f.can_id = id;
            return ::send(peer.get(), &f, sizeof(f), 0) == static_cast<ssize_t>(sizeof(f));
        };
        QVERIFY(sendFrame(0x181) && sendFrame(0x182));
        const unsigned char shortMessage[8] = {};
        QCOMPARE(::send(peer.get(), shortMessage, sizeof(shortMessage), 0), static_cast<ssize_t>(8));
        QVERIFY(sendFrame(0x183));
        can_frame in{};
        QCOMPARE(transport.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x181});
        QCOMPARE(transport.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x182});
        QCOMPARE(transport.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Malformed);
        QCOMPARE(transport.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x183});
        QCOMPARE(transport.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Timeout);
        peer = UniqueFd();
        QCOMPARE(transport.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Closed);
    }

    void socketCanReceiveReportsTimeoutMalformedAndClosed() {
        std::array<int, 2> fds{};
        QCOMPARE(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds.data()), 0);
        SocketCanTransport transport{UniqueFd(fds[0]), "pair"};
        UniqueFd peer{fds[1]};
        can_frame frame{};
        QCOMPARE(transport.receive(frame, std::chrono::milliseconds(10)), CanIoStatus::Timeout);
        const unsigned char shortMessage[8] = {};
        QCOMPARE(::send(peer.get(), shortMessage, sizeof(shortMessage), 0), static_cast<ssize_t>(8));
        QCOMPARE(transport.receive(frame, std::chrono::milliseconds(100)), CanIoStatus::Malformed);
        const unsigned char longMessage[sizeof(can_frame) + 4] = {};
        QCOMPARE(::send(peer.get(), longMessage, sizeof(longMessage), 0),
                 static_cast<ssize_t>(sizeof(longMessage)));
        QCOMPARE(transport.receive(frame, std::chrono::milliseconds(100)), CanIoStatus::Malformed);
        peer = UniqueFd();
        QCOMPARE(transport.receive(frame, std::chrono::milliseconds(100)), CanIoStatus::Closed);
        QCOMPARE(transport.send(frame), CanIoStatus::Closed);
    }

    void sdlProbeSeesVirtualJoystick() {
        const SdlJoystickSystem sdl;  // keeps SDL up while the virtual device exists
        QCOMPARE(probeSdlJoystick(0).state, DeviceState::Absent);
        const int index = SDL_JoystickAttachVirtual(SDL_JOYSTICK_TYPE_GAMECONTROLLER, 6, 4, 0);
        QVERIFY2(index >= 0, SDL_GetError());
        const auto status = probeSdlJoystick(index);
        QCOMPARE(status.state, DeviceState::Ready);
        QCOMPARE(status.backend, std::string("sdl"));
        QVERIFY2(status.detail.find("joystick " + std::to_string(index)) == 0, status.detail.c_str());
        QCOMPARE(probeSdlJoystick(index + 1).state, DeviceState::Absent);
        QCOMPARE(SDL_JoystickDetachVirtual(index), 0);
        QCOMPARE(probeSdlJoystick(index).state, DeviceState::Absent);
    }

    void selfCheckReportsEveryBackendAndMarksSelection() {
        QTemporaryDir dir;
        QVERIFY(cv::imwrite(dir.path().toStdString() + "/x.png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(1))));
        config::Config config;
        config.set("devices.ultrasound.source=folder");
        config.set("devices.ultrasound.folder=" + dir.path().toStdString());
        config.set("devices.robot.backend=socketcan");
        config.set("devices.robot.can_interface=sonopilot-no0");
        const auto statuses = selfCheck(config);
        QCOMPARE(statuses.size(), 5U);
        QStringList roles;
        for (const auto& s : statuses) {
            roles << QString::fromStdString(s.role);
            QVERIFY(!s.detail.empty());
        }
        QCOMPARE(roles, QStringList({"ultrasound", "robot", "robot", "robot", "joystick"}));
        // The configuration selects the folder, the SocketCAN bus (not the simulated ones) and the joystick.
        QVERIFY(statuses[0].selected && !statuses[1].selected && statuses[2].selected &&
                !statuses[3].selected && statuses[4].selected);
        QCOMPARE(statuses[3].backend, std::string("sim"));
        QCOMPARE(statuses[3].state, DeviceState::Ready);
        QCOMPARE(statuses[0].state, DeviceState::Ready);
        QCOMPARE(statuses[1].state, DeviceState::Ready);  // the simulated drives enable
        QCOMPARE(statuses[2].state, DeviceState::Unavailable);
        QVERIFY(statuses[2].detail.find("sonopilot-no0") != std::string::npos);
    }

    void stateNamesAreDistinct() {
        QSet<QString> names;
        for (const auto s : {DeviceState::Ready, DeviceState::Absent, DeviceState::Unavailable,
                             DeviceState::NotConfigured}) {
            const auto n = stateName(s);
            names.insert(QString::fromUtf8(n.data(), static_cast<qsizetype>(n.size())));
        }
        QCOMPARE(names.size(), 4);
    }
};

QTEST_GUILESS_MAIN(TestDevices)
#include "test_devices.moc"
