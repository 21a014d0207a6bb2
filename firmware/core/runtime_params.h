/*
 * runtime_params.h - from the configuration (SI, validated) to the
 * parameters of the kinematics and the controllers. One place, so that the
 * command parser and the cycle derive the same numbers.
 */
#ifndef MODICAS_RUNTIME_PARAMS_H
#define MODICAS_RUNTIME_PARAMS_H

#include "config.h"
#include "control/ctl_params.h"
#include "kin/pa10_kin.h"

#ifdef __cplusplus
extern "C" {
#endif

void runtime_kin_from_config(const modicas_config *cfg, pa10_kin_params *kin);
void runtime_ctl_from_config(const modicas_config *cfg, const pa10_kin_params *kin,
                             double dt, ctl_params *p);

#ifdef __cplusplus
}
#endif

#endif
