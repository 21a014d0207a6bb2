// The CiA 402 power drive state machine (hal/can_cia402.c): the drive's
// transition table, the statusword both ways, and the master's choice of
// controlword, checked against the figure and tables of CiA 402-2.
#include <gtest/gtest.h>

extern "C" {
#include "can_cia402.h"
#include "can_profile.h"
}

namespace {

struct Tr {
  int number;  // CiA 402 transition number
  cia402_state from;
  uint16_t cw;
  cia402_state to;
};

// Every transition of the figure with the controlword that causes it.
const Tr kTable[] = {
    {2, CIA402_SWITCH_ON_DISABLED, 0x0006, CIA402_READY_TO_SWITCH_ON},
    {3, CIA402_READY_TO_SWITCH_ON, 0x0007, CIA402_SWITCHED_ON},
    {4, CIA402_SWITCHED_ON, 0x000F, CIA402_OPERATION_ENABLED},
    {5, CIA402_OPERATION_ENABLED, 0x0007, CIA402_SWITCHED_ON},
    {6, CIA402_SWITCHED_ON, 0x0006, CIA402_READY_TO_SWITCH_ON},
    {7, CIA402_READY_TO_SWITCH_ON, 0x0000, CIA402_SWITCH_ON_DISABLED},
    {7, CIA402_READY_TO_SWITCH_ON, 0x0002, CIA402_SWITCH_ON_DISABLED},
    {8, CIA402_OPERATION_ENABLED, 0x0006, CIA402_READY_TO_SWITCH_ON},
    {9, CIA402_OPERATION_ENABLED, 0x0000, CIA402_SWITCH_ON_DISABLED},
    {10, CIA402_SWITCHED_ON, 0x0000, CIA402_SWITCH_ON_DISABLED},
    {10, CIA402_SWITCHED_ON, 0x0002, CIA402_SWITCH_ON_DISABLED},
    {11, CIA402_OPERATION_ENABLED, 0x0002, CIA402_QUICK_STOP_ACTIVE},
    {12, CIA402_QUICK_STOP_ACTIVE, 0x0000, CIA402_SWITCH_ON_DISABLED},
    {15, CIA402_FAULT, 0x0080, CIA402_SWITCH_ON_DISABLED},
};

}  // namespace

TEST(CanCia402, EveryTransitionOfTheFigure) {
  for (const Tr &t : kTable) {
    cia402_cmd c = cia402_decode(t.cw, 0x0000);
    EXPECT_EQ(cia402_step(t.from, c), t.to)
        << "transition " << t.number << " from " << cia402_state_name(t.from) << " cw 0x"
        << std::hex << t.cw;
  }
}

TEST(CanCia402, AutomaticTransitions) {
  EXPECT_EQ(cia402_step(CIA402_NOT_READY, CIA402_CMD_NONE), CIA402_SWITCH_ON_DISABLED);  // 1
  EXPECT_EQ(cia402_step(CIA402_FAULT_REACTION_ACTIVE, CIA402_CMD_NONE), CIA402_FAULT);    // 14
}

TEST(CanCia402, CommandsThatDoNotApplyKeepTheState) {
  EXPECT_EQ(cia402_step(CIA402_SWITCH_ON_DISABLED, CIA402_CMD_ENABLE_OPERATION),
            CIA402_SWITCH_ON_DISABLED);
  EXPECT_EQ(cia402_step(CIA402_FAULT, CIA402_CMD_ENABLE_OPERATION), CIA402_FAULT);
  EXPECT_EQ(cia402_step(CIA402_FAULT, CIA402_CMD_SHUTDOWN), CIA402_FAULT);
  EXPECT_EQ(cia402_step(CIA402_OPERATION_ENABLED, CIA402_CMD_ENABLE_OPERATION),
            CIA402_OPERATION_ENABLED);
}

TEST(CanCia402, FaultResetIsARisingEdgeOfBit7) {
  EXPECT_EQ(cia402_decode(0x0080, 0x0000), CIA402_CMD_FAULT_RESET);
  EXPECT_EQ(cia402_decode(0x0080, 0x0080), CIA402_CMD_NONE);  // held: no new edge
  EXPECT_EQ(cia402_decode(0x008F, 0x0000), CIA402_CMD_FAULT_RESET);  // other bits ignored
  EXPECT_EQ(cia402_step(CIA402_FAULT, cia402_decode(0x0080, 0x0080)), CIA402_FAULT);
}

TEST(CanCia402, DecodeFollowsTheBitPatternsOfTheCommandTable) {
  // bits 3..0: x110 shutdown, 0111 switch on, 1111 enable op, xx0x disable
  // voltage, x01x quick stop
  EXPECT_EQ(cia402_decode(0x0006, 0), CIA402_CMD_SHUTDOWN);
  EXPECT_EQ(cia402_decode(0x000E, 0), CIA402_CMD_SHUTDOWN);
  EXPECT_EQ(cia402_decode(0x0007, 0), CIA402_CMD_SWITCH_ON);
  EXPECT_EQ(cia402_decode(0x000F, 0), CIA402_CMD_ENABLE_OPERATION);
  EXPECT_EQ(cia402_decode(0x0000, 0), CIA402_CMD_DISABLE_VOLTAGE);
  EXPECT_EQ(cia402_decode(0x000D, 0), CIA402_CMD_DISABLE_VOLTAGE);
  EXPECT_EQ(cia402_decode(0x0002, 0), CIA402_CMD_QUICK_STOP);
  EXPECT_EQ(cia402_decode(0x000B, 0), CIA402_CMD_QUICK_STOP);
}

TEST(CanCia402, StatuswordRoundTripsEveryState) {
  for (int s = 0; s < CIA402__COUNT; s++) {
    uint16_t sw = cia402_statusword_bits((cia402_state)s);
    // manufacturer bits (brake, echo) must not disturb the decoding
    uint16_t noisy = sw | CANP_SW_BRAKE_APPLIED | CANP_SW_SYNC_ECHO_MASK | CANP_SW_REMOTE;
    EXPECT_EQ(cia402_from_statusword(sw), (cia402_state)s) << cia402_state_name((cia402_state)s);
    EXPECT_EQ(cia402_from_statusword(noisy), (cia402_state)s);
  }
  // the values of CiA 402's table
  EXPECT_EQ(cia402_statusword_bits(CIA402_OPERATION_ENABLED) & 0x6F, 0x27);
  EXPECT_EQ(cia402_statusword_bits(CIA402_SWITCH_ON_DISABLED) & 0x4F, 0x40);
  EXPECT_EQ(cia402_statusword_bits(CIA402_FAULT) & 0x4F, 0x08);
}

TEST(CanCia402, MasterBringsADriveToOperationEnabledInThreeCycles) {
  cia402_state s = CIA402_SWITCH_ON_DISABLED;
  uint16_t prev = 0;
  int cycles = 0;
  while (s != CIA402_OPERATION_ENABLED && cycles < 10) {
    uint16_t cw = cia402_next_controlword(s, CIA402_OPERATION_ENABLED, 0);
    s = cia402_step(s, cia402_decode(cw, prev));
    prev = cw;
    cycles++;
  }
  EXPECT_EQ(s, CIA402_OPERATION_ENABLED);
  EXPECT_EQ(cycles, 3);  // shutdown, switch on, enable operation
}

TEST(CanCia402, MasterSwitchesTheServoOffWithShutdownAndStaysInFaultWithoutReset) {
  EXPECT_EQ(cia402_next_controlword(CIA402_OPERATION_ENABLED, CIA402_READY_TO_SWITCH_ON, 0),
            CANP_CW_SHUTDOWN);
  EXPECT_EQ(cia402_step(CIA402_OPERATION_ENABLED, cia402_decode(CANP_CW_SHUTDOWN, 0x000F)),
            CIA402_READY_TO_SWITCH_ON);
  for (int target : {CIA402_OPERATION_ENABLED, CIA402_READY_TO_SWITCH_ON}) {
    uint16_t cw = cia402_next_controlword(CIA402_FAULT, (cia402_state)target, 0);
    EXPECT_EQ(cw & CANP_CW_FAULT_RESET, 0);
    EXPECT_EQ(cia402_step(CIA402_FAULT, cia402_decode(cw, 0)), CIA402_FAULT);
  }
  uint16_t reset = cia402_next_controlword(CIA402_FAULT, CIA402_OPERATION_ENABLED, 1);
  EXPECT_EQ(cia402_step(CIA402_FAULT, cia402_decode(reset, 0)), CIA402_SWITCH_ON_DISABLED);
}

TEST(CanCia402, MasterLeavesQuickStopThroughSwitchOnDisabled) {
  uint16_t cw = cia402_next_controlword(CIA402_QUICK_STOP_ACTIVE, CIA402_OPERATION_ENABLED, 0);
  EXPECT_EQ(cia402_step(CIA402_QUICK_STOP_ACTIVE, cia402_decode(cw, 0)),
            CIA402_SWITCH_ON_DISABLED);
}
