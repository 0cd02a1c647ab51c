// sonopilot: the single executable. `sonopilot --help` lists the commands; with no arguments it prints help
// until the operator console (a later issue) opens instead.

#include <QCoreApplication>
#include <QLocale>
#include <QTextStream>
#include <QTranslator>
#include <cstdio>

#include "cli/command.hpp"

int main(int argc, char* argv[]) {
    QCoreApplication app(argc, argv);
    QCoreApplication::setApplicationName(QStringLiteral("sonopilot"));

    // The compiled translations are embedded under :/i18n (translations/*.ts); the system locale picks one.
    QTranslator translator;
    if (translator.load(QLocale(), QStringLiteral("sonopilot"), QStringLiteral("_"),
                        QStringLiteral(":/i18n"))) {
        QCoreApplication::installTranslator(&translator);
    }

    QTextStream out(stdout);
    QTextStream err(stderr);
    return sonopilot::cli::dispatch(QCoreApplication::arguments(), out, err);
}
