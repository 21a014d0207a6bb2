/*
 * check_rt.c - the readiness report of the real-time PC (see check_rt.h,
 * docs/check-rt.md for every check, its value and what it should be).
 */
#include "core/check_rt.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include "can_link.h"

#define CAP_IPC_LOCK_BIT 14 /* linux/capability.h */
#define CAP_SYS_NICE_BIT 23

void check_rt_expect_default(check_rt_expect *e)
{
    memset(e, 0, sizeof(*e));
    e->root = "";
    e->cpu = -1;
    e->priority = 80;
    e->period_s = 1e-3;
    e->measure_s = 10.0;
    e->late_p99_max_s = 0.05 * e->period_s; /* 5 % of the period */
    e->late_max_max_s = 0.20 * e->period_s; /* 20 % */
    e->can_iface = NULL;
    e->can_bitrate = 1000000;
    e->can_restart_ms = 100;
    e->can_txqueuelen = 1000;
}

/* ---- helpers --------------------------------------------------------------- */

static void add(check_rt_report *r, const char *name, check_verdict v, const char *expected,
                const char *fmt, ...) __attribute__((format(printf, 5, 6)));

static void add(check_rt_report *r, const char *name, check_verdict v, const char *expected,
                const char *fmt, ...)
{
    if (r->n >= CHECK_RT_MAX)
        return;
    check_rt_item *it = &r->item[r->n++];
    snprintf(it->name, sizeof(it->name), "%s", name);
    it->verdict = v;
    snprintf(it->expected, sizeof(it->expected), "%s", expected);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(it->value, sizeof(it->value), fmt, ap);
    va_end(ap);
    if (v == CHECK_FAIL)
        r->failed++;
}

/* Read root+path into buf, trailing white space removed. 0, or -1 (absent). */
static int read_text(const char *root, const char *path, char *buf, size_t n)
{
    char full[512];
    snprintf(full, sizeof(full), "%s%s", root ? root : "", path);
    FILE *f = fopen(full, "r");
    if (!f)
        return -1;
    size_t got = fread(buf, 1, n - 1, f);
    fclose(f);
    buf[got] = '\0';
    while (got > 0 && isspace((unsigned char)buf[got - 1]))
        buf[--got] = '\0';
    return 0;
}

int check_rt_cpulist_has(const char *list, int cpu)
{
    const char *p = list;
    while (p && *p) {
        while (*p == ',' || isspace((unsigned char)*p))
            p++;
        if (!isdigit((unsigned char)*p))
            return 0;
        char *end;
        long a = strtol(p, &end, 10), b = a;
        if (*end == '-') {
            b = strtol(end + 1, &end, 10);
            /* "0-15:2/4" (nohz_full's group syntax) is not expected here */
        }
        if (cpu >= a && cpu <= b)
            return 1;
        p = end;
    }
    return 0;
}

/* The soft limit in /proc/self/limits for a line starting with `what`:
 * -1 = unlimited, -2 = not found. */
static long long read_limit(const char *root, const char *what)
{
    char buf[4096];
    if (read_text(root, "/proc/self/limits", buf, sizeof(buf)) != 0)
        return -2;
    const char *p = strstr(buf, what);
    if (!p)
        return -2;
    p += strlen(what);
    while (*p == ' ')
        p++;
    if (strncmp(p, "unlimited", 9) == 0)
        return -1;
    return strtoll(p, NULL, 10);
}

/* Does the process hold capability `bit` (CapEff in /proc/self/status)? */
static int has_cap(const char *root, int bit)
{
    char buf[4096];
    if (read_text(root, "/proc/self/status", buf, sizeof(buf)) != 0)
        return 0;
    const char *p = strstr(buf, "CapEff:");
    if (!p)
        return 0;
    unsigned long long caps = strtoull(p + 7, NULL, 16);
    return (int)((caps >> bit) & 1ULL);
}

/* ---- the system ------------------------------------------------------------ */

static void check_kernel(const check_rt_expect *e, check_rt_report *r)
{
    char rt[16] = "", ver[256] = "", rel[128] = "";
    read_text(e->root, "/proc/sys/kernel/osrelease", rel, sizeof(rel));
    int have_rt_file = read_text(e->root, "/sys/kernel/realtime", rt, sizeof(rt)) == 0;
    read_text(e->root, "/proc/sys/kernel/version", ver, sizeof(ver));
    int is_rt = (have_rt_file && strcmp(rt, "1") == 0) || strstr(ver, "PREEMPT_RT") != NULL;
    add(r, "preempt_rt", is_rt ? CHECK_PASS : CHECK_FAIL,
        "a PREEMPT_RT kernel (Debian: linux-image-rt-amd64)", "%s%s%s", rel, *rel ? " " : "",
        ver);

    char cs[64] = "";
    if (read_text(e->root, "/sys/devices/system/clocksource/clocksource0/current_clocksource",
                  cs, sizeof(cs)) != 0)
        snprintf(cs, sizeof(cs), "(unknown)");
    add(r, "clocksource", strcmp(cs, "tsc") == 0 ? CHECK_PASS : CHECK_FAIL, "tsc", "%s", cs);

    char v[64] = "";
    if (read_text(e->root, "/proc/sys/kernel/sched_rt_runtime_us", v, sizeof(v)) != 0)
        snprintf(v, sizeof(v), "(unknown)");
    add(r, "sched_rt_runtime_us", strcmp(v, "-1") == 0 ? CHECK_PASS : CHECK_FAIL,
        "-1 (no RT throttling: the cycle is never paused for other tasks)", "%s", v);

    char dev[512];
    snprintf(dev, sizeof(dev), "%s/dev/cpu_dma_latency", e->root ? e->root : "");
    int dma = access(dev, W_OK) == 0;
    add(r, "cpu_dma_latency", dma ? CHECK_PASS : CHECK_FAIL,
        "present and writable (modicasd holds it at 0 us while it runs realtime)", "%s",
        dma ? "present, writable" : (access(dev, F_OK) == 0 ? "present, not writable" : "absent"));
}

static void check_cpu(const check_rt_expect *e, check_rt_report *r)
{
    char online[256] = "";
    read_text(e->root, "/sys/devices/system/cpu/online", online, sizeof(online));
    const char *dep = "a control CPU";
    if (e->cpu < 0) {
        add(r, "control_cpu", CHECK_FAIL, "a CPU for the cycle ([executive] rt_cpu), isolated",
            "none ([executive] rt_cpu = -1; CPUs online %s)", online);
        const char *names[] = { "cpu_governor", "isolcpus", "nohz_full", "rcu_nocbs",
                                "smt_sibling" };
        for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++)
            add(r, names[i], CHECK_SKIP, dep, "no control CPU configured");
        return;
    }
    int on = check_rt_cpulist_has(online, e->cpu);
    add(r, "control_cpu", on ? CHECK_PASS : CHECK_FAIL, "an online CPU", "CPU %d (%s; online %s)",
        e->cpu, on ? "online" : "not online", online);

    char path[256], gov[64];
    snprintf(path, sizeof(path), "/sys/devices/system/cpu/cpu%d/cpufreq/scaling_governor", e->cpu);
    if (read_text(e->root, path, gov, sizeof(gov)) != 0)
        add(r, "cpu_governor", CHECK_PASS, "performance (or no cpufreq driver)",
            "no cpufreq driver (the firmware sets the frequency)");
    else
        add(r, "cpu_governor", strcmp(gov, "performance") == 0 ? CHECK_PASS : CHECK_FAIL,
            "performance", "%s", gov);

    char iso[256] = "", nohz[256] = "", cmdline[4096] = "";
    read_text(e->root, "/sys/devices/system/cpu/isolated", iso, sizeof(iso));
    int have_nohz = read_text(e->root, "/sys/devices/system/cpu/nohz_full", nohz, sizeof(nohz)) == 0;
    if (strcmp(nohz, "(null)") == 0)
        nohz[0] = '\0';
    read_text(e->root, "/proc/cmdline", cmdline, sizeof(cmdline));
    int in_iso = check_rt_cpulist_has(iso, e->cpu);
    char want[96];
    snprintf(want, sizeof(want), "CPU %d isolated (isolcpus=%d)", e->cpu, e->cpu);
    add(r, "isolcpus", in_iso ? CHECK_PASS : CHECK_FAIL, want, "isolated: %s",
        *iso ? iso : "none");
    int in_nohz = check_rt_cpulist_has(nohz, e->cpu);
    snprintf(want, sizeof(want), "CPU %d tickless (nohz_full=%d)", e->cpu, e->cpu);
    add(r, "nohz_full", in_nohz ? CHECK_PASS : CHECK_FAIL, want, "nohz_full: %s",
        *nohz ? nohz : (have_nohz ? "none" : "not supported by this kernel"));

    /* rcu_nocbs= on the command line, or implied by nohz_full (kernel-parameters.txt) */
    const char *rn = strstr(cmdline, "rcu_nocbs=");
    char rlist[256] = "";
    if (rn) {
        rn += strlen("rcu_nocbs=");
        size_t k = strcspn(rn, " ");
        if (k >= sizeof(rlist))
            k = sizeof(rlist) - 1;
        memcpy(rlist, rn, k);
        rlist[k] = '\0';
    }
    snprintf(want, sizeof(want), "CPU %d without RCU callbacks (rcu_nocbs=%d or nohz_full)",
             e->cpu, e->cpu);
    if (check_rt_cpulist_has(rlist, e->cpu))
        add(r, "rcu_nocbs", CHECK_PASS, want, "rcu_nocbs=%s", rlist);
    else if (in_nohz)
        add(r, "rcu_nocbs", CHECK_PASS, want, "implied by nohz_full=%s", nohz);
    else
        add(r, "rcu_nocbs", CHECK_FAIL, want, "%s", *rlist ? rlist : "not set");

    char sib[128] = "";
    snprintf(path, sizeof(path), "/sys/devices/system/cpu/cpu%d/topology/thread_siblings_list",
             e->cpu);
    read_text(e->root, path, sib, sizeof(sib));
    /* every sibling other than the control CPU must be isolated too (or offline) */
    char bad[128] = "";
    size_t bl = 0;
    for (int c = 0; c < 1024; c++) {
        if (c == e->cpu || !check_rt_cpulist_has(sib, c))
            continue;
        if (check_rt_cpulist_has(online, c) && !check_rt_cpulist_has(iso, c))
            bl += (size_t)snprintf(bad + bl, bl < sizeof(bad) ? sizeof(bad) - bl : 0, "%s%d",
                                   bl ? "," : "", c);
        if (bl >= sizeof(bad))
            break;
    }
    add(r, "smt_sibling", bad[0] ? CHECK_FAIL : CHECK_PASS,
        "no SMT sibling busy with other work (SMT off, or the sibling offline or isolated)",
        "siblings %s%s%s", *sib ? sib : "(unknown)", bad[0] ? "; not isolated: " : "", bad);
}

static void check_limits(const check_rt_expect *e, check_rt_report *r)
{
    long long ml = read_limit(e->root, "Max locked memory");
    int ipc = has_cap(e->root, CAP_IPC_LOCK_BIT);
    char val[96];
    if (ml == -1)
        snprintf(val, sizeof(val), "unlimited");
    else if (ml == -2)
        snprintf(val, sizeof(val), "(unknown)");
    else
        snprintf(val, sizeof(val), "%lld bytes", ml);
    add(r, "memlock", (ml == -1 || ipc) ? CHECK_PASS : CHECK_FAIL,
        "unlimited (LimitMEMLOCK=infinity) or CAP_IPC_LOCK", "%s%s", val,
        ipc ? ", CAP_IPC_LOCK held" : "");

    long long rp = read_limit(e->root, "Max realtime priority");
    int nice = has_cap(e->root, CAP_SYS_NICE_BIT);
    if (rp == -1)
        snprintf(val, sizeof(val), "unlimited");
    else if (rp == -2)
        snprintf(val, sizeof(val), "(unknown)");
    else
        snprintf(val, sizeof(val), "%lld", rp);
    char want[96];
    snprintf(want, sizeof(want), ">= %d (LimitRTPRIO) or CAP_SYS_NICE", e->priority);
    add(r, "rtprio", (rp == -1 || rp >= e->priority || nice) ? CHECK_PASS : CHECK_FAIL, want,
        "%s%s", val, nice ? ", CAP_SYS_NICE held" : "");
}

int check_rt_system(const check_rt_expect *e, check_rt_report *r, char *err, size_t errlen)
{
    if (!e || !r || !(e->period_s > 0) || e->priority < 1 || e->priority > 99) {
        snprintf(err, errlen, "check-rt: bad expectation (period %g s, priority %d)",
                 e ? e->period_s : 0.0, e ? e->priority : 0);
        return -1;
    }
    check_kernel(e, r);
    check_cpu(e, r);
    check_limits(e, r);
    return 0;
}

/* ---- CAN --------------------------------------------------------------------- */

int check_rt_can(const check_rt_expect *e, check_rt_report *r, char *err, size_t errlen)
{
    (void)err;
    (void)errlen;
    static const char *names[] = { "can_link", "can_bitrate", "can_restart_ms", "can_txqueuelen",
                                   "can_errors" };
    const size_t nn = sizeof(names) / sizeof(names[0]);
    if (!e->can_iface) {
        for (size_t i = 0; i < nn; i++)
            add(r, names[i], CHECK_SKIP, "the HAL on CAN ([hal] instance = pa10_can)",
                "the HAL is not on CAN");
        return 0;
    }
    can_link_info li;
    char why[256];
    if (can_link_query(e->can_iface, &li, why, sizeof(why)) != 0) {
        add(r, "can_link", CHECK_FAIL, "a CAN controller, up", "%s", why);
        for (size_t i = 1; i < nn; i++)
            add(r, names[i], CHECK_SKIP, "a CAN interface", "no interface");
        return 0;
    }
    int real = strcmp(li.kind, "can") == 0;
    add(r, "can_link", (real && li.up && li.running) ? CHECK_PASS : CHECK_FAIL,
        "a CAN controller (kind can), UP and RUNNING", "%s: kind %s%s, %s%s, mtu %d",
        e->can_iface, li.kind[0] ? li.kind : "(none)", real ? "" : " (not a controller)",
        li.up ? "UP" : "DOWN", li.running ? ", RUNNING" : "", li.mtu);

    char want[96];
    if (e->can_data_bitrate)
        snprintf(want, sizeof(want), "%u bit/s, data phase %u bit/s", e->can_bitrate,
                 e->can_data_bitrate);
    else
        snprintf(want, sizeof(want), "%u bit/s", e->can_bitrate);
    if (!li.has_timing)
        add(r, "can_bitrate", CHECK_FAIL, want, "no bit timing (%s)", li.kind[0] ? li.kind : "not CAN");
    else {
        char data[48] = "";
        if (li.data_bitrate)
            snprintf(data, sizeof(data), ", data phase %u bit/s", li.data_bitrate);
        add(r, "can_bitrate",
            (li.bitrate == e->can_bitrate &&
             (!e->can_data_bitrate || li.data_bitrate == e->can_data_bitrate))
                ? CHECK_PASS
                : CHECK_FAIL,
            want, "%u bit/s, sample point %.1f %%%s", li.bitrate, li.sample_point / 10.0, data);
    }

    if (e->can_restart_ms)
        snprintf(want, sizeof(want), "%u ms (automatic restart after bus-off)", e->can_restart_ms);
    else
        snprintf(want, sizeof(want), "any");
    if (!li.has_timing)
        add(r, "can_restart_ms", CHECK_FAIL, want, "not a controller (%s)", li.kind[0] ? li.kind : "not CAN");
    else
        add(r, "can_restart_ms",
            (!e->can_restart_ms || li.restart_ms == e->can_restart_ms) ? CHECK_PASS : CHECK_FAIL,
            want, "%u ms", li.restart_ms);

    snprintf(want, sizeof(want), ">= %u frames", e->can_txqueuelen);
    add(r, "can_txqueuelen", li.txqueuelen >= e->can_txqueuelen ? CHECK_PASS : CHECK_FAIL, want,
        "%u frames", li.txqueuelen);

    if (!li.has_timing)
        add(r, "can_errors", CHECK_FAIL, "ERROR-ACTIVE", "no controller state (%s)", li.kind[0] ? li.kind : "not CAN");
    else
        add(r, "can_errors", li.state == CAN_LINK_ERROR_ACTIVE ? CHECK_PASS : CHECK_FAIL,
            "ERROR-ACTIVE", "%s, tx errors %u, rx errors %u (counters%s), netdev rx_errors %llu "
            "tx_errors %llu", can_link_state_name(li.state), li.txerr, li.rxerr,
            li.has_berr ? "" : " not reported by the driver", (unsigned long long)li.rx_errors,
            (unsigned long long)li.tx_errors);
    return 0;
}

/* ---- the measurement ------------------------------------------------------- */

typedef struct {
    const check_rt_expect *e;
    check_rt_report *r;
} lat_ctx;

static void ts_add(struct timespec *t, long ns)
{
    t->tv_nsec += ns;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec++;
    }
}

static void *lat_thread(void *arg)
{
    lat_ctx *c = arg;
    check_rt_report *r = c->r;
    struct sched_param sp;
    int pol = -1;
    pthread_getschedparam(pthread_self(), &pol, &sp);
    r->fifo = pol == SCHED_FIFO && sp.sched_priority == c->e->priority;
    if (c->e->cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        r->pinned = pthread_getaffinity_np(pthread_self(), sizeof(set), &set) == 0 &&
                    CPU_COUNT(&set) == 1 && CPU_ISSET(c->e->cpu, &set) && sched_getcpu() == c->e->cpu;
    }
    const long period_ns = (long)llround(c->e->period_s * 1e9);
    const uint64_t n = (uint64_t)llround(c->e->measure_s / c->e->period_s);
    struct timespec next, woke;
    clock_gettime(CLOCK_MONOTONIC, &next);
    ts_add(&next, period_ns);
    for (uint64_t i = 0; i < n; i++) {
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
        }
        clock_gettime(CLOCK_MONOTONIC, &woke);
        double late = (double)(woke.tv_sec - next.tv_sec) + (double)(woke.tv_nsec - next.tv_nsec) * 1e-9;
        long bin = late < 0 ? 0 : (long)(late * 1e6);
        if (bin >= EXEC_HIST_BINS)
            bin = EXEC_HIST_BINS - 1;
        r->hist[bin]++;
        if (late > r->late_max_s)
            r->late_max_s = late;
        r->samples++;
        ts_add(&next, period_ns);
    }
    return NULL;
}

int check_rt_latency(const check_rt_expect *e, check_rt_report *r, char *err, size_t errlen)
{
    char want[CHECK_RT_TEXT];
    snprintf(want, sizeof(want), "p99 <= %.0f us, max <= %.0f us, SCHED_FIFO %d%s%s",
             e->late_p99_max_s * 1e6, e->late_max_max_s * 1e6, e->priority,
             e->cpu >= 0 ? " on the control CPU" : "", "");
    if (!(e->measure_s > 0)) {
        add(r, "wakeup_latency", CHECK_SKIP, want, "not measured");
        return 0;
    }
    if (e->measure_s > 3600 || e->period_s < 1e-5) {
        snprintf(err, errlen, "check-rt: measurement of %g s at %g s is out of range",
                 e->measure_s, e->period_s);
        return -1;
    }
    memset(r->hist, 0, sizeof(r->hist));
    r->samples = 0;
    r->late_max_s = 0;
    r->fifo = r->pinned = 0;
#if !defined(__SANITIZE_THREAD__) && !defined(__SANITIZE_ADDRESS__)
    int locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0; /* as the executive does */
#else
    int locked = 0;
#endif
    lat_ctx c = { e, r };
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    struct sched_param sp = { .sched_priority = e->priority };
    pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
    pthread_attr_setschedparam(&attr, &sp);
    if (e->cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(e->cpu, &set);
        pthread_attr_setaffinity_np(&attr, sizeof(set), &set);
    }
    pthread_t th;
    int rc = pthread_create(&th, &attr, lat_thread, &c);
    pthread_attr_destroy(&attr);
    const char *how = "";
    if (rc != 0) {
        /* no SCHED_FIFO (or no such CPU): measure anyway, at normal priority */
        how = " (SCHED_FIFO refused: measured at normal priority)";
        pthread_attr_init(&attr);
        rc = pthread_create(&th, &attr, lat_thread, &c);
        pthread_attr_destroy(&attr);
        if (rc != 0) {
            snprintf(err, errlen, "check-rt: pthread_create: %s", strerror(rc));
            return -1;
        }
    }
    pthread_join(th, NULL);
#if !defined(__SANITIZE_THREAD__) && !defined(__SANITIZE_ADDRESS__)
    if (locked)
        munlockall();
#endif
    r->measured = 1;
    r->period_s = e->period_s;
    r->late_p50_s = exec_hist_percentile(r->hist, 0.50);
    r->late_p99_s = exec_hist_percentile(r->hist, 0.99);
    int ok = r->fifo && (e->cpu < 0 || r->pinned) && r->late_p99_s <= e->late_p99_max_s &&
             r->late_max_s <= e->late_max_max_s;
    if (e->cpu < 0)
        ok = 0; /* no control CPU: the number says little */
    add(r, "wakeup_latency", ok ? CHECK_PASS : CHECK_FAIL, want,
        "p50 %.1f us, p99 %.1f us, max %.1f us over %llu wake-ups at %.0f Hz; %s%s%s%s",
        r->late_p50_s * 1e6, r->late_p99_s * 1e6, r->late_max_s * 1e6,
        (unsigned long long)r->samples, 1.0 / e->period_s,
        r->fifo ? "SCHED_FIFO" : "not SCHED_FIFO", e->cpu < 0 ? ", not pinned" : (r->pinned ? ", pinned" : ", not pinned"),
        locked ? ", memory locked" : "", how);
    return 0;
}

int check_rt_run(const check_rt_expect *e, check_rt_report *r, char *err, size_t errlen)
{
    r->n = 0;
    r->failed = 0;
    r->measured = 0;
    if (check_rt_system(e, r, err, errlen) != 0)
        return -1;
    if (check_rt_can(e, r, err, errlen) != 0)
        return -1;
    return check_rt_latency(e, r, err, errlen);
}

/* ---- output ------------------------------------------------------------------ */

static const char *verdict_name(check_verdict v)
{
    return v == CHECK_PASS ? "pass" : v == CHECK_FAIL ? "fail" : "skip";
}

void check_rt_write_text(FILE *out, const check_rt_report *r)
{
    fprintf(out, "%-20s %-5s %-58s %s\n", "check", "", "value", "should be");
    for (int i = 0; i < r->n; i++) {
        const check_rt_item *it = &r->item[i];
        fprintf(out, "%-20s %-5s %-58s %s\n", it->name, verdict_name(it->verdict), it->value,
                it->expected);
    }
    if (r->failed == 0) {
        fprintf(out, "\nready: every check passed\n");
        return;
    }
    fprintf(out, "\nnot ready: %d check%s failed:", r->failed, r->failed == 1 ? "" : "s");
    for (int i = 0; i < r->n; i++)
        if (r->item[i].verdict == CHECK_FAIL)
            fprintf(out, " %s", r->item[i].name);
    fprintf(out, "\n");
}

static void json_str(FILE *out, const char *s)
{
    fputc('"', out);
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            fprintf(out, "\\%c", ch);
        else if (ch < 0x20)
            fprintf(out, "\\u%04x", ch);
        else
            fputc(ch, out);
    }
    fputc('"', out);
}

void check_rt_write_json(FILE *out, const check_rt_report *r)
{
    fprintf(out, "{\"ready\": %s, \"failed\": [", r->failed == 0 ? "true" : "false");
    int k = 0;
    for (int i = 0; i < r->n; i++)
        if (r->item[i].verdict == CHECK_FAIL) {
            fprintf(out, "%s", k++ ? ", " : "");
            json_str(out, r->item[i].name);
        }
    fprintf(out, "],\n \"checks\": {");
    for (int i = 0; i < r->n; i++) {
        const check_rt_item *it = &r->item[i];
        fprintf(out, "%s\n  ", i ? "," : "");
        json_str(out, it->name);
        fprintf(out, ": {\"verdict\": \"%s\", \"value\": ", verdict_name(it->verdict));
        json_str(out, it->value);
        fprintf(out, ", \"expected\": ");
        json_str(out, it->expected);
        fprintf(out, "}");
    }
    fprintf(out, "},\n \"latency\": {\"measured\": %s, \"period_s\": %.9f",
            r->measured ? "true" : "false", r->period_s);
    if (r->measured)
        fprintf(out,
                ", \"samples\": %llu, \"p50_s\": %.9f, \"p99_s\": %.9f, \"max_s\": %.9f, "
                "\"fifo\": %s, \"pinned\": %s",
                (unsigned long long)r->samples, r->late_p50_s, r->late_p99_s, r->late_max_s,
                r->fifo ? "true" : "false", r->pinned ? "true" : "false");
    fprintf(out, "}}\n");
}
