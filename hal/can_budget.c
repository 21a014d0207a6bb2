/*
 * can_budget.c - frame lengths on the bus; see can_budget.h.
 */
#include "can_budget.h"

unsigned can_classic_bits(unsigned n, int worst)
{
    if (n > 8)
        n = 8;
    unsigned bits = 47 + 8 * n;
    if (worst)
        bits += (34 + 8 * n - 1) / 4;
    return bits;
}

void can_fd_bits(unsigned n, int worst, unsigned *nominal_bits, unsigned *data_bits)
{
    unsigned crc = n <= 16 ? 17u : 21u;
    unsigned fixed = n <= 16 ? 6u : 7u;
    unsigned nominal = 17 + 12;
    unsigned data = 5 + 8 * n + 4 + crc + fixed + 1;
    if (worst) {
        /* dynamic stuffing from SOF to the end of the data field: one bit
         * per 4 after the first; the nominal phase holds 17 of those bits */
        unsigned total = (17 + 5 + 8 * n - 1) / 4;
        unsigned arb = (17 - 1) / 4;
        nominal += arb;
        data += total - arb;
    }
    *nominal_bits = nominal;
    *data_bits = data;
}

double can_classic_time(unsigned n, double nominal_bps, int worst)
{
    return (double)can_classic_bits(n, worst) / nominal_bps;
}

double can_fd_time(unsigned n, double nominal_bps, double data_bps, int worst)
{
    unsigned a, d;
    can_fd_bits(n, worst, &a, &d);
    return (double)a / nominal_bps + (double)d / data_bps;
}
