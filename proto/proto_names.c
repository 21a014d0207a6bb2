/*
 * proto_names.c - the names of proto/names.def (see proto_wire.h).
 */
#include "proto_wire.h"

#include <stddef.h>
#include <strings.h>

typedef struct {
    int value;
    const char *name;
} name_of;

static const char *lookup(const name_of *t, size_t n, int v)
{
    for (size_t i = 0; i < n; i++)
        if (t[i].value == v)
            return t[i].name;
    return "?";
}

static int reverse(const name_of *t, size_t n, const char *name)
{
    if (!name)
        return -1;
    for (size_t i = 0; i < n; i++)
        if (strcasecmp(t[i].name, name) == 0)
            return t[i].value;
    return -1;
}

#define N(t) (sizeof(t) / sizeof(t[0]))

static const name_of cmds[] = {
#define PROTO_NAME_CMD(name, value) { value, #name },
#include "names.def"
};
static const name_of states[] = {
#define PROTO_NAME_STATE(name, value, text) { value, text },
#include "names.def"
};
static const name_of subs[] = {
#define PROTO_NAME_SUB(name, value) { value, #name },
#include "names.def"
};
static const name_of vars[] = {
#define PROTO_NAME_VAR(name, value, text) { value, text },
#include "names.def"
};
static const name_of errs[] = {
#define PROTO_NAME_ERR(name, value) { value, #name },
#include "names.def"
};
static const name_of acks[] = {
#define PROTO_NAME_ACK(name, value, text) { value, text },
#include "names.def"
};

const char *proto_cmd_name(int kind) { return lookup(cmds, N(cmds), kind); }
const char *proto_state_name(int state) { return lookup(states, N(states), state); }
const char *proto_substate_name(int sub) { return lookup(subs, N(subs), sub); }
const char *proto_var_name(int var) { return lookup(vars, N(vars), var); }
const char *proto_error_name(int code) { return lookup(errs, N(errs), code); }
const char *proto_ack_name(int kind) { return lookup(acks, N(acks), kind); }
int proto_cmd_from_name(const char *name) { return reverse(cmds, N(cmds), name); }
int proto_var_from_name(const char *name) { return reverse(vars, N(vars), name); }
