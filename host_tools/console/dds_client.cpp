// dds_client.cpp - see dds_client.hpp.
#include "dds_client.hpp"

#include <cstring>

#include "proto_text.h"

static void on_tel(void *user, const modicas_tel *t)
{
  dds_client *d = static_cast<dds_client *>(user);
  if (t->loop < 2) d->count[t->loop]++;
  d->last_rx = t->host_time;
  {
    std::lock_guard<std::mutex> g(d->tel_mu);
    d->tel_gen++;
  }
  d->tel_cv.notify_all();
}

static int open_one(const dds_client_options *o, int commands, modicas_client **out, std::string *err)
{
  modicas_options mo;
  modicas_options_default(&mo);
  mo.domain = o->domain;
  mo.partition = o->partition;
  mo.security = o->security;
  mo.connect_timeout_s = o->connect_timeout_s;
  mo.commands = commands;
  char e[256] = "";
  int rc = modicas_open(&mo, out, e, sizeof e);
  if (rc != MODICAS_OK) {
    *err = std::string("modicas_open: ") + modicas_strerror(rc) + ": " + e;
    return -1;
  }
  return 0;
}

int dds_client_open(dds_client *d, const dds_client_options *o, std::string *err)
{
  if (open_one(o, 0, &d->drm, err) != 0) return -1;
  char e[256] = "";
  if (modicas_drm_start(d->drm, 0, 1, on_tel, d, e, sizeof e) != MODICAS_OK) {
    *err = std::string("DRM: ") + e;
    dds_client_close(d);
    return -1;
  }
  if (open_one(o, 1, &d->cmd, err) != 0) {
    dds_client_close(d);
    return -1;
  }
  for (auto &t : d->task)
    if (open_one(o, 1, &t, err) != 0) {
      dds_client_close(d);
      return -1;
    }
  return 0;
}

void dds_client_close(dds_client *d)
{
  for (int i = 0; i < DDS_TASK_CLIENTS; i++) {
    if (d->task[i] && !d->task_abandoned[i]) modicas_close(d->task[i]);
    d->task[i] = nullptr;
  }
  if (d->cmd) modicas_close(d->cmd);
  d->cmd = nullptr;
  if (d->drm) {
    modicas_drm_stop(d->drm);
    modicas_close(d->drm);
  }
  d->drm = nullptr;
}

int dds_client_latest(dds_client *d, uint16_t loop, modicas_tel *out)
{
  if (!d->drm) return 0;
  return modicas_drm_latest(d->drm, loop, out);
}

int dds_client_send_line(dds_client *d, const char *line, double timeout_s, modicas_result *res,
                         char *err, size_t errlen)
{
  proto_command c;
  if (proto_text_command(line, &c, err, errlen) != 0) return MODICAS_E_USAGE;
  modicas_result tmp;
  std::lock_guard<std::mutex> g(d->cmd_lock);
  if (!d->cmd) {
    snprintf(err, errlen, "no target");
    return MODICAS_E_NOTARGET;
  }
  return modicas_send_command(d->cmd, &c, 0, timeout_s, res ? res : &tmp, err, errlen);
}
