// host_steps.hpp - the steps the host's automatic procedures share
// (calibrate-tool, calibrate-nav, register-patient; the console's tool
// calibration): one command line in the scenario syntax of docs/scenario.md
// sent and acknowledged, and bringing the target up to RUNNING.
//
// Both return a MODICAS_* code (libmodicas.h) and, on failure, a message in
// *err that names the command: a line the parser refuses is MODICAS_E_USAGE,
// a command the target refuses MODICAS_E_REFUSED with its reason.
#pragma once

#include <string>

extern "C" {
#include "libmodicas.h"
}

// Parses `text` (proto_text_command) and sends it; `wait`: until its
// TSK-DONE; res (may be nullptr) gets the reply.
int host_send_text(modicas_client *m, const std::string &text, bool wait, double timeout,
                   modicas_result *res, std::string *err);

// INIT, START (and UNLOCK unless every brake is released, with `unlock`) as
// the target's state needs; refused with a latched fault (RESET first) or
// a target that is exiting.
int host_bring_up(modicas_client *m, bool unlock, std::string *err);
