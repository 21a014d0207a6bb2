/*
 * can_budget.h - how long a frame occupies the bus, for the bus-load budget
 * (docs/can-profile.md) and the benchmark (bench/can_load.c). Pure.
 *
 * Classic CAN, 11-bit identifier, n data bytes, including the 3-bit
 * interframe space (Davis, Burns, Bril, Lukkien 2007):
 *     bits = 47 + 8n + stuff,  worst-case stuff = floor((34 + 8n - 1) / 4)
 * CAN FD (ISO 11898-1:2015), 11-bit identifier, bit-rate switch:
 *     nominal phase: SOF, ID, RRS, IDE, FDF, res, BRS (17) + their worst
 *       dynamic stuff floor(16/4) = 4, then ACK slot, ACK delimiter, EOF,
 *       IFS (12)                                    = 33 bits (29 unstuffed)
 *     data phase: ESI + DLC (5) + 8n + dynamic stuff of the data
 *       + stuff count with parity (4) + CRC (17 for n <= 16, else 21)
 *       + fixed stuff bits (6 resp. 7) + CRC delimiter (1)
 * "worst" adds the dynamic stuff bits; without it, only the fixed ones.
 */
#ifndef MODICAS_CAN_BUDGET_H
#define MODICAS_CAN_BUDGET_H

#ifdef __cplusplus
extern "C" {
#endif

/* Bits of a classic frame with n (0..8) data bytes, IFS included. */
unsigned can_classic_bits(unsigned n, int worst);

/* An FD frame with n (a valid FD length) data bytes: bits of the nominal
 * and of the data phase. */
void can_fd_bits(unsigned n, int worst, unsigned *nominal_bits, unsigned *data_bits);

/* Time on the bus [s]: classic at nominal_bps; FD with BRS at
 * nominal_bps / data_bps. */
double can_classic_time(unsigned n, double nominal_bps, int worst);
double can_fd_time(unsigned n, double nominal_bps, double data_bps, int worst);

#ifdef __cplusplus
}
#endif

#endif
