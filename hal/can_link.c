/*
 * can_link.c - one rtnetlink RTM_GETLINK request for a CAN interface (see
 * can_link.h). The attribute layout is the kernel's (linux/can/netlink.h,
 * drivers/net/can/dev/netlink.c): IFLA_LINKINFO { IFLA_INFO_KIND "can",
 * IFLA_INFO_DATA { IFLA_CAN_BITTIMING, IFLA_CAN_RESTART_MS, IFLA_CAN_STATE,
 * IFLA_CAN_BERR_COUNTER, IFLA_CAN_DATA_BITTIMING } }.
 */
#include "can_link.h"

#include <errno.h>
#include <linux/can/netlink.h>
#include <linux/if_link.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

const char *can_link_state_name(can_link_state s)
{
    switch (s) {
    case CAN_LINK_ERROR_ACTIVE: return "ERROR-ACTIVE";
    case CAN_LINK_ERROR_WARNING: return "ERROR-WARNING";
    case CAN_LINK_ERROR_PASSIVE: return "ERROR-PASSIVE";
    case CAN_LINK_BUS_OFF: return "BUS-OFF";
    case CAN_LINK_STOPPED: return "STOPPED";
    case CAN_LINK_SLEEPING: return "SLEEPING";
    default: return "UNKNOWN";
    }
}

/* The attributes nested in `a`, by type (types above max are ignored). */
static void parse_nested(const struct rtattr *a, const struct rtattr **tb, int max)
{
    memset(tb, 0, sizeof(*tb) * (size_t)(max + 1));
    int len = (int)RTA_PAYLOAD(a);
    for (const struct rtattr *r = RTA_DATA(a); RTA_OK(r, len); r = RTA_NEXT(r, len)) {
        int t = r->rta_type & ~NLA_F_NESTED;
        if (t <= max && !tb[t])
            tb[t] = r;
    }
}

static void parse_can_data(const struct rtattr *data, can_link_info *out)
{
    const struct rtattr *tb[IFLA_CAN_MAX + 1];
    parse_nested(data, tb, IFLA_CAN_MAX);
    if (tb[IFLA_CAN_BITTIMING] && RTA_PAYLOAD(tb[IFLA_CAN_BITTIMING]) >= sizeof(struct can_bittiming)) {
        struct can_bittiming bt;
        memcpy(&bt, RTA_DATA(tb[IFLA_CAN_BITTIMING]), sizeof(bt));
        out->has_timing = 1;
        out->bitrate = bt.bitrate;
        out->sample_point = bt.sample_point;
    }
    if (tb[IFLA_CAN_DATA_BITTIMING] &&
        RTA_PAYLOAD(tb[IFLA_CAN_DATA_BITTIMING]) >= sizeof(struct can_bittiming)) {
        struct can_bittiming bt;
        memcpy(&bt, RTA_DATA(tb[IFLA_CAN_DATA_BITTIMING]), sizeof(bt));
        out->data_bitrate = bt.bitrate;
    }
    if (tb[IFLA_CAN_RESTART_MS] && RTA_PAYLOAD(tb[IFLA_CAN_RESTART_MS]) >= sizeof(uint32_t))
        memcpy(&out->restart_ms, RTA_DATA(tb[IFLA_CAN_RESTART_MS]), sizeof(uint32_t));
    if (tb[IFLA_CAN_STATE] && RTA_PAYLOAD(tb[IFLA_CAN_STATE]) >= sizeof(uint32_t)) {
        uint32_t s;
        memcpy(&s, RTA_DATA(tb[IFLA_CAN_STATE]), sizeof(s));
        out->state = s <= CAN_STATE_SLEEPING ? (can_link_state)s : CAN_LINK_STATE_UNKNOWN;
    }
    if (tb[IFLA_CAN_BERR_COUNTER] &&
        RTA_PAYLOAD(tb[IFLA_CAN_BERR_COUNTER]) >= sizeof(struct can_berr_counter)) {
        struct can_berr_counter bc;
        memcpy(&bc, RTA_DATA(tb[IFLA_CAN_BERR_COUNTER]), sizeof(bc));
        out->has_berr = 1;
        out->txerr = bc.txerr;
        out->rxerr = bc.rxerr;
    }
}

static int parse_link(const struct nlmsghdr *h, can_link_info *out)
{
    const struct ifinfomsg *ifi = NLMSG_DATA(h);
    out->up = (ifi->ifi_flags & IFF_UP) != 0;
    out->running = (ifi->ifi_flags & IFF_RUNNING) != 0;
    int len = (int)IFLA_PAYLOAD(h);
    for (const struct rtattr *a = IFLA_RTA(ifi); RTA_OK(a, len); a = RTA_NEXT(a, len)) {
        switch (a->rta_type) {
        case IFLA_MTU:
            if (RTA_PAYLOAD(a) >= sizeof(uint32_t)) {
                uint32_t v;
                memcpy(&v, RTA_DATA(a), sizeof(v));
                out->mtu = (int)v;
            }
            break;
        case IFLA_TXQLEN:
            if (RTA_PAYLOAD(a) >= sizeof(uint32_t))
                memcpy(&out->txqueuelen, RTA_DATA(a), sizeof(uint32_t));
            break;
        case IFLA_STATS64:
            if (RTA_PAYLOAD(a) >= sizeof(struct rtnl_link_stats64)) {
                struct rtnl_link_stats64 s;
                memcpy(&s, RTA_DATA(a), sizeof(s));
                out->rx_errors = s.rx_errors;
                out->tx_errors = s.tx_errors;
            }
            break;
        case IFLA_LINKINFO: {
            const struct rtattr *tb[IFLA_INFO_MAX + 1];
            parse_nested(a, tb, IFLA_INFO_MAX);
            if (tb[IFLA_INFO_KIND]) {
                size_t n = RTA_PAYLOAD(tb[IFLA_INFO_KIND]);
                if (n >= sizeof(out->kind))
                    n = sizeof(out->kind) - 1;
                memcpy(out->kind, RTA_DATA(tb[IFLA_INFO_KIND]), n);
                out->kind[n] = '\0';
            }
            if (tb[IFLA_INFO_DATA] && strcmp(out->kind, "can") == 0)
                parse_can_data(tb[IFLA_INFO_DATA], out);
            break;
        }
        default:
            break;
        }
    }
    return 0;
}

int can_link_query(const char *ifname, can_link_info *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    out->state = CAN_LINK_STATE_UNKNOWN;
    unsigned idx = ifname ? if_nametoindex(ifname) : 0;
    if (idx == 0) {
        snprintf(err, errlen, "%s: no such network interface", ifname ? ifname : "(null)");
        return -1;
    }
    int fd = socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
    if (fd < 0) {
        snprintf(err, errlen, "netlink socket: %s", strerror(errno));
        return -1;
    }
    struct timeval tv = { 2, 0 };
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    struct {
        struct nlmsghdr h;
        struct ifinfomsg i;
    } req;
    memset(&req, 0, sizeof(req));
    req.h.nlmsg_len = NLMSG_LENGTH(sizeof(req.i));
    req.h.nlmsg_type = RTM_GETLINK;
    req.h.nlmsg_flags = NLM_F_REQUEST;
    req.h.nlmsg_seq = 1;
    req.i.ifi_family = AF_UNSPEC;
    req.i.ifi_index = (int)idx;
    if (send(fd, &req, req.h.nlmsg_len, 0) < 0) {
        snprintf(err, errlen, "netlink send: %s", strerror(errno));
        close(fd);
        return -1;
    }
    char buf[32768]; /* not the cycle: a diagnostic call, on its stack */
    ssize_t n = recv(fd, buf, sizeof(buf), 0);
    close(fd);
    if (n < 0) {
        snprintf(err, errlen, "netlink recv: %s", strerror(errno));
        return -1;
    }
    int len = (int)n;
    for (const struct nlmsghdr *h = (const struct nlmsghdr *)buf; NLMSG_OK(h, (unsigned)len);
         h = NLMSG_NEXT(h, len)) {
        if (h->nlmsg_type == NLMSG_ERROR) {
            const struct nlmsgerr *e = NLMSG_DATA(h);
            snprintf(err, errlen, "%s: netlink: %s", ifname, strerror(-e->error));
            return -1;
        }
        if (h->nlmsg_type == RTM_NEWLINK) {
            parse_link(h, out);
            return 0;
        }
    }
    snprintf(err, errlen, "%s: netlink gave no link message", ifname);
    return -1;
}
