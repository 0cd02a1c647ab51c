#include <QCoreApplication>

#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/log.hpp"
#include "sonopilot/devices/self_check.hpp"
#include "sonopilot/sim/ultrasound_source.hpp"

namespace sonopilot::cli {
namespace {

const log::Category kLog{"selfcheck"};

class SelfCheckCommand final : public Command {
    Q_DECLARE_TR_FUNCTIONS(SelfCheckCommand)

public:
    QString name() const override { return QStringLiteral("selfcheck"); }
    QString summary() const override { return tr("Ask every device backend for its status."); }

    void addOptions(QCommandLineParser& parser) const override {
        parser.addOption({"json", tr("Print one JSON object per backend.")});
        parser.addOption({"require-ready", tr("Fail (exit 1) unless every selected backend is ready.")});
    }

    ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) override {
        if (!args.isEmpty()) {
            throw UsageError(tr("unexpected argument '%1'").arg(args.first()).toStdString());
        }
        // The hardware backends, and the virtual patient: the default "hardware", a backend like the others.
        auto statuses = devices::selfCheck(context.config);
        auto sim = sim::SimUltrasoundSource::probe(context.config.getString("devices.ultrasound.subject"));
        sim.selected = context.config.getString("devices.ultrasound.source") == sim.backend;
        statuses.insert(statuses.begin(), std::move(sim));
        bool allSelectedReady = true;
        for (const auto& s : statuses) {
            const auto state = devices::stateName(s.state);
            kLog.log(log::Level::Info, "%s/%s%s: %.*s: %s", s.role.c_str(), s.backend.c_str(),
                     s.selected ? " (selected)" : "", static_cast<int>(state.size()), state.data(),
                     s.detail.c_str());
            if (s.selected && s.state != devices::DeviceState::Ready) {
                allSelectedReady = false;
            }
            if (parser.isSet(QStringLiteral("json"))) {
                const nlohmann::json line = {{"role", s.role},
                                             {"backend", s.backend},
                                             {"selected", s.selected},
                                             {"state", state},
                                             {"detail", s.detail}};
                context.out << QString::fromStdString(line.dump()) << "\n";
            } else {
                context.out
                    << QString::fromStdString(s.role).leftJustified(11)
                    << QString::fromStdString(s.backend).leftJustified(10) << (s.selected ? "* " : "  ")
                    << QString::fromUtf8(state.data(), static_cast<qsizetype>(state.size())).leftJustified(15)
                    << QString::fromStdString(s.detail) << "\n";
            }
        }
        if (!parser.isSet(QStringLiteral("json"))) {
            context.out << tr("* = selected by the configuration") << "\n";
        }
        if (parser.isSet(QStringLiteral("require-ready")) && !allSelectedReady) {
            context.err << tr("selfcheck: a selected device backend is not ready") << "\n";
            return ExitCode::JobFailed;
        }
        return ExitCode::Ok;
    }
};

}  // namespace

std::unique_ptr<Command> makeSelfCheckCommand() {
    return std::make_unique<SelfCheckCommand>();
}

}  // namespace sonopilot::cli
