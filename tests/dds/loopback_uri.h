/*
 * loopback_uri.h - the Cyclone DDS configuration every DDS test and the
 * comm benchmark put into CYCLONEDDS_URI for themselves: the loopback
 * interface only, no multicast, discovery by unicast to 127.0.0.1 (up to
 * 40 participants per domain). Tests use distinct domains so that they
 * can run side by side.
 */
#ifndef MODICAS_LOOPBACK_URI_H
#define MODICAS_LOOPBACK_URI_H

#define MODICAS_LOOPBACK_URI                                                              \
    "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/>" \
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"           \
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40"               \
    "</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>" \
    "</Domain></CycloneDDS>"

#endif
