// host_steps.cpp - see host_steps.hpp.
#include "host_steps.hpp"

extern "C" {
#include "proto_text.h"
}

int host_send_text(modicas_client *m, const std::string &text, bool wait, double timeout,
                   modicas_result *res, std::string *err) {
  proto_command c;
  char e[512] = "";
  if (proto_text_command(text.c_str(), &c, e, sizeof e) != 0) {
    *err = text + ": " + e;
    return MODICAS_E_USAGE;
  }
  modicas_result r;
  int rc = modicas_send_command(m, &c, wait ? MODICAS_WAIT : 0, timeout, res ? res : &r, e, sizeof e);
  if (rc != MODICAS_OK) {
    const modicas_result &rr = res ? *res : r;
    *err = text + ": " + (rc == MODICAS_E_REFUSED ? std::string("refused: ") + rr.done.reason : std::string(e));
  }
  return rc;
}

int host_bring_up(modicas_client *m, bool unlock, std::string *err) {
  modicas_result res;
  int rc = host_send_text(m, "GET state", false, 5.0, &res, err);
  if (rc != MODICAS_OK) return rc;
  int n = 0;
  const double *st = modicas_reply_get(&res, "state", &n);
  const double *faults = modicas_reply_get(&res, "faults", &n);
  const double *brakes = modicas_reply_get(&res, "brakes_released", &n);
  if (!st || !faults || !brakes) {
    *err = "GET state: the reply lacks state / faults / brakes_released";
    return MODICAS_E_MDL;
  }
  if (*faults != 0) {
    *err = "a fault is latched on the target: RESET it first (modicas reset)";
    return MODICAS_E_REFUSED;
  }
  int state = static_cast<int>(*st);
  if (state == PROTO_STATE_CONFIG && (rc = host_send_text(m, "INIT", false, 30.0, nullptr, err)) != MODICAS_OK)
    return rc;
  if (state <= PROTO_STATE_WAIT && (rc = host_send_text(m, "START", false, 10.0, nullptr, err)) != MODICAS_OK)
    return rc;
  if (state > PROTO_STATE_RUNNING) {
    *err = "the target is exiting";
    return MODICAS_E_REFUSED;
  }
  if (unlock && static_cast<int>(*brakes) != 0x3f &&
      (rc = host_send_text(m, "UNLOCK", false, 10.0, nullptr, err)) != MODICAS_OK)
    return rc;
  return MODICAS_OK;
}
