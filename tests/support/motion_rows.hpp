#pragma once
// The data rows shared by the motion tests: every test of the kinematics and the limiter runs on both
// mechanisms.
#include <QtTest>

#include "sonopilot/motion/geometry.hpp"

Q_DECLARE_METATYPE(sonopilot::motion::Mechanism)

namespace sonopilot::testing {

inline void addMechanismRows() {
    QTest::addColumn<motion::Mechanism>("mechanism");
    QTest::newRow("6-UPS") << motion::Mechanism::Ups;
    QTest::newRow("6-RUS") << motion::Mechanism::Rus;
}

}  // namespace sonopilot::testing
