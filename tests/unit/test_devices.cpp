// Device backends: the image-folder source, the CAN transports with real can_frame bytes (SocketCAN over a
// socketpair, and the in-process link of the simulated bus, which must behave alike), SDL joysticks through
// SDL's own virtual joystick, and the self-check.

#include <QTemporaryDir>
#include <QtTest>
#include <array>
#include <fstream>
#include <functional>
#include <memory>
#include <span>
#include <thread>
#include <vector>

#include <SDL.h>
#include <sys/socket.h>
#include <unistd.h>
#include <opencv2/imgcodecs.hpp>

#include "sonopilot/core/errors.hpp"
#include "sonopilot/devices/image_folder_source.hpp"
#include "sonopilot/devices/in_process_can.hpp"
#include "sonopilot/devices/sdl_joystick.hpp"
#include "sonopilot/devices/self_check.hpp"
#include "sonopilot/devices/socketcan.hpp"

using namespace sonopilot;
using namespace sonopilot::devices;

Q_DECLARE_METATYPE(cv::Mat)

namespace {

// A CAN transport under test and its peer: a SocketCanTransport over socketpair(AF_UNIX, SOCK_SEQPACKET), or
// the in-process link. rawToA puts one message of any size at `a` from the peer's side.
struct TransportPair {
    std::unique_ptr<CanTransport> a;
    std::unique_ptr<CanTransport> b;
    std::function<bool(const void*, std::size_t)> rawToA;
};

TransportPair transportPair(const QByteArray& kind) {
    TransportPair p;
    if (kind == "socketpair") {
        std::array<int, 2> fds{};
        if (::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds.data()) != 0) {
            qFatal("socketpair failed");
        }
        p.a = std::make_unique<SocketCanTransport>(UniqueFd(fds[0]), "pair-a");
        p.b = std::make_unique<SocketCanTransport>(UniqueFd(fds[1]), "pair-b");
        p.rawToA = [fd = fds[1]](const void* data, std::size_t size) {
            return ::send(fd, data, size, 0) == static_cast<ssize_t>(size);
        };
    } else {
        auto [a, b] = InProcessCanEnd::link("pair-a", "pair-b");
        InProcessCanEnd* peer = b.get();
        p.a = std::move(a);
        p.b = std::move(b);
        p.rawToA = [peer](const void* data, std::size_t size) {
            return peer->sendRaw({static_cast<const unsigned char*>(data), size}) == CanIoStatus::Ok;
        };
    }
    return p;
}

void addTransportRows() {
    QTest::addColumn<QByteArray>("transport");
    QTest::newRow("socketpair") << QByteArray("socketpair");
    QTest::newRow("in-process") << QByteArray("in-process");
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

    void canFramesCross_data() { addTransportRows(); }
    void canFramesCross() {
        QFETCH(QByteArray, transport);
        auto p = transportPair(transport);
        can_frame out{};
        out.can_id = 0x181;  // TPDO1 of node 1
        out.len = 6;
        const unsigned char payload[] = {0x37, 0x06, 0x10, 0x27, 0x00, 0x00};
        std::memcpy(out.data, payload, sizeof(payload));
        QCOMPARE(p.a->send(out), CanIoStatus::Ok);
        can_frame in{};
        QCOMPARE(p.b->receive(in, std::chrono::milliseconds(100)), CanIoStatus::Ok);
        QCOMPARE(std::memcmp(&in, &out, sizeof(can_frame)), 0);  // the 16 bytes, as sent
    }

    void canBatchesKeepOrder_data() {
        QTest::addColumn<QByteArray>("transport");
        QTest::addColumn<int>("frames");
        const int batch = static_cast<int>(SocketCanTransport::kBatch);
        for (const char* kind : {"socketpair", "in-process"}) {
            QTest::addRow("%s, one", kind) << QByteArray(kind) << 1;
            QTest::addRow("%s, a control cycle", kind) << QByteArray(kind) << 7;
            QTest::addRow("%s, one batch", kind) << QByteArray(kind) << batch;
            QTest::addRow("%s, past a batch", kind) << QByteArray(kind) << batch + 1;
            QTest::addRow("%s, several batches", kind) << QByteArray(kind) << 40;
        }
    }
    void canBatchesKeepOrder() {
        QFETCH(QByteArray, transport);
        QFETCH(int, frames);
        auto p = transportPair(transport);
        std::vector<can_frame> out(static_cast<std::size_t>(frames));
        for (int i = 0; i < frames; ++i) {
            can_frame& f = out[static_cast<std::size_t>(i)];
            f.can_id = 0x200U + static_cast<canid_t>(i);
            f.len = 1;
            f.data[0] = static_cast<std::uint8_t>(i);
        }
        const auto sent = p.a->send(std::span<const can_frame>(out));
        QCOMPARE(sent.status, CanIoStatus::Ok);
        QCOMPARE(sent.sent, out.size());
        can_frame in{};
        for (int i = 0; i < frames; ++i) {
            QCOMPARE(p.b->receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
            QCOMPARE(in.can_id, 0x200U + static_cast<canid_t>(i));
            QCOMPARE(static_cast<int>(in.data[0]), i);
        }
        QCOMPARE(p.b->receive(in, std::chrono::milliseconds(0)), CanIoStatus::Timeout);
    }

    // The drain of a cycle: one drain takes what is queued; a frame sent during it is the next drain's.
    void canDrainsWhatIsQueuedOnce_data() { addTransportRows(); }
    void canDrainsWhatIsQueuedOnce() {
        QFETCH(QByteArray, transport);
        auto p = transportPair(transport);
        CanTransport& a = *p.a;
        CanTransport& b = *p.b;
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
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Timeout);  // what was queued is taken: this drain ends
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Ok);       // the next drain reads it
        QCOMPARE(in.can_id, canid_t{0x183});
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Timeout);
        QCOMPARE(b.receiveQueued(in), CanIoStatus::Timeout);  // nothing queued: a drain that finds nothing
        // More than a socket's batch: the drain reads on.
        for (int i = 0; i < static_cast<int>(SocketCanTransport::kBatch) + 3; ++i) {
            QVERIFY(sendId(0x200U + static_cast<canid_t>(i)));
        }
        int drained = 0;
        while (b.receiveQueued(in) == CanIoStatus::Ok) {
            QCOMPARE(in.can_id, 0x200U + static_cast<canid_t>(drained));
            ++drained;
        }
        QCOMPARE(drained, static_cast<int>(SocketCanTransport::kBatch) + 3);
        // And receive() still reads what arrives.
        QVERIFY(sendId(0x184));
        QCOMPARE(b.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x184});
    }

    void canMarksTheMalformedMessageInPlace_data() { addTransportRows(); }
    void canMarksTheMalformedMessageInPlace() {
        QFETCH(QByteArray, transport);
        auto p = transportPair(transport);
        // All queued before the first receive, so that one read takes them together.
        const auto sendFrame = [&p](canid_t id) {
            can_frame f{};
            f.can_id = id;
            return p.rawToA(&f, sizeof(f));
        };
        QVERIFY(sendFrame(0x181) && sendFrame(0x182));
        const unsigned char shortMessage[8] = {};
        QVERIFY(p.rawToA(shortMessage, sizeof(shortMessage)));
        QVERIFY(sendFrame(0x183));
        CanTransport& a = *p.a;
        can_frame in{};
        QCOMPARE(a.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x181});
        QCOMPARE(a.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x182});
        QCOMPARE(a.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Malformed);
        QCOMPARE(a.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0x183});
        QCOMPARE(a.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Timeout);
        p.b.reset();
        QCOMPARE(a.receive(in, std::chrono::milliseconds(0)), CanIoStatus::Closed);
    }

    void canReceiveReportsTimeoutMalformedAndClosed_data() { addTransportRows(); }
    void canReceiveReportsTimeoutMalformedAndClosed() {
        QFETCH(QByteArray, transport);
        auto p = transportPair(transport);
        CanTransport& a = *p.a;
        can_frame frame{};
        QCOMPARE(a.receive(frame, std::chrono::milliseconds(10)), CanIoStatus::Timeout);
        const unsigned char shortMessage[8] = {};
        QVERIFY(p.rawToA(shortMessage, sizeof(shortMessage)));
        QCOMPARE(a.receive(frame, std::chrono::milliseconds(100)), CanIoStatus::Malformed);
        const unsigned char longMessage[sizeof(can_frame) + 4] = {};
        QVERIFY(p.rawToA(longMessage, sizeof(longMessage)));
        QCOMPARE(a.receive(frame, std::chrono::milliseconds(100)), CanIoStatus::Malformed);
        p.b.reset();
        QCOMPARE(a.receive(frame, std::chrono::milliseconds(100)), CanIoStatus::Closed);
        QCOMPARE(a.send(frame), CanIoStatus::Closed);
    }

    // A receive that waits wakes when a frame arrives from another thread, before its timeout.
    void canReceiveWaitsForAFrame_data() { addTransportRows(); }
    void canReceiveWaitsForAFrame() {
        QFETCH(QByteArray, transport);
        auto p = transportPair(transport);
        CanTransport& b = *p.b;
        std::jthread sender([&a = *p.a] {
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
            can_frame f{};
            f.can_id = 0x701;
            (void)a.send(f);
        });
        can_frame in{};
        const auto t0 = std::chrono::steady_clock::now();
        QCOMPARE(b.receive(in, std::chrono::milliseconds(5000)), CanIoStatus::Ok);
        QVERIFY(std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(4000));
        QCOMPARE(in.can_id, canid_t{0x701});
    }

    // The in-process link's own behaviour: a full queue refuses the rest of a batch, as a socket's buffer
    // does, and a second end on a side keeps that side open.
    void inProcessLinkRefusesWhatDoesNotFitAndKeepsADuplicatedSideOpen() {
        auto [a, b] = InProcessCanEnd::link("a", "b");
        std::vector<can_frame> out(InProcessCanEnd::kCapacity + 5);
        for (std::size_t i = 0; i < out.size(); ++i) {
            out[i].can_id = static_cast<canid_t>(i & CAN_SFF_MASK);
        }
        const auto sent = a->send(std::span<const can_frame>(out));
        QCOMPARE(sent.status, CanIoStatus::Error);
        QCOMPARE(sent.sent, InProcessCanEnd::kCapacity);
        can_frame in{};
        QCOMPARE(b->receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{0});
        QCOMPARE(a->send(out[0]), CanIoStatus::Ok);  // one place free again
        QCOMPARE(a->send(out[0]), CanIoStatus::Error);
        auto twin = b->duplicate();
        QCOMPARE(twin->name(), std::string("b"));
        b.reset();
        QCOMPARE(a->send(out[0]), CanIoStatus::Error);  // still open through the twin, and still full
        QCOMPARE(twin->receive(in, std::chrono::milliseconds(0)), CanIoStatus::Ok);
        QCOMPARE(in.can_id, canid_t{1});
        QCOMPARE(a->send(out[0]), CanIoStatus::Ok);
        twin.reset();
        QCOMPARE(a->send(out[0]), CanIoStatus::Closed);
        QVERIFY(!a->restart());  // no restarter
        bool restarted = false;
        a->setRestarter([&restarted] { return restarted = true; });
        QVERIFY(a->restart());
        QVERIFY(restarted);
        QCOMPARE(a->takeDrops(), 0U);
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
