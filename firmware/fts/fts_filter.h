/*
 * fts_filter.h - the two filters of HPL-FTS (thesis 5.1, Fig. 5.2: "mean
 * value calculation" and "filtering"): a moving mean over a few samples and
 * the tremor low-pass, a Butterworth low-pass of order 1..4 made of
 * cascaded second-order sections (biquads) by the bilinear transform with
 * pre-warping, at the loop's sampling rate. docs/fts.md gives the design
 * numbers (attenuation in the tremor band 8-12 Hz, group delay).
 *
 * Why a 4th-order Butterworth at 4.5 Hz by default: physiological tremor
 * sits at 8-12 Hz, voluntary guiding motion below about 2 Hz. The 4th order
 * is the lowest that gives >= 20 dB over the whole tremor band while its
 * pass band stays flat to 2 Hz (-0.01 dB); a 2nd order with the same 20 dB at
 * 8 Hz needs fc = 2.5 Hz, loses 1.4 dB at 2 Hz and has as much delay
 * (about 90 ms). A notch at 10 Hz alone would let 8 and 12 Hz through.
 *
 * Contract:
 *   - fts_lowpass_design() checks its arguments and computes coefficients;
 *     it is not real-time (tan, cos) but allocates nothing.
 *   - fts_lowpass_step() is real-time: a few multiply-adds per channel.
 *   - The first sample after fts_lowpass_reset() initialises every section
 *     to its steady state for that input (no start transient: the output
 *     equals the input), because a step of the tool's weight at the first
 *     sample would otherwise ring through the guidance.
 *   - cutoff 0 means "off": the output is the input.
 * Direct form II transposed, double precision: at fc/fs = 0.0045 (4.5 Hz at
 * 1 kHz) the poles sit at 0.97 from z = 1, well inside what doubles resolve.
 *
 * Units: [Hz], [s]. No heap, no globals.
 */
#ifndef MODICAS_FTS_FILTER_H
#define MODICAS_FTS_FILTER_H

#ifdef __cplusplus
extern "C" {
#endif

#define FTS_CH 6                /* channels: Fx Fy Fz Mx My Mz */
#define FTS_LP_MAX_ORDER 4
#define FTS_LP_MAX_SECTIONS 2
#define FTS_MEAN_MAX 16         /* longest moving mean [samples] */

enum fts_filter_status {
    FTS_FILTER_OK = 0,
    FTS_FILTER_EINVAL = -1      /* order outside 1..4, fs <= 0, fc not in [0, 0.45 fs) */
};

/* One section: y = b0 x + s1; s1 = b1 x - a1 y + s2; s2 = b2 x - a2 y. */
typedef struct {
    double b0, b1, b2, a1, a2;
} fts_biquad;

typedef struct {
    int order;                  /* 1..4; 0: off (pass-through) */
    int n_sections;
    double fs, fc;              /* sampling rate, cut-off [Hz] */
    fts_biquad sec[FTS_LP_MAX_SECTIONS];
} fts_lowpass_design_t;

typedef struct {
    fts_lowpass_design_t d;
    double s[FTS_LP_MAX_SECTIONS][FTS_CH][2];
    int primed;                 /* 0 until the first sample */
} fts_lowpass;

/* Butterworth low-pass of the given order at cut-off fc [Hz] for sampling
 * rate fs [Hz]; fc = 0: off. FTS_FILTER_OK or FTS_FILTER_EINVAL (d is then
 * set to "off"). */
int fts_lowpass_design(fts_lowpass_design_t *d, int order, double fc, double fs);

/* Frequency response at f [Hz]: magnitude [1] and group delay [s] (either
 * pointer may be NULL). FTS_FILTER_OK or FTS_FILTER_EINVAL (f < 0 or above
 * fs / 2). */
int fts_lowpass_response(const fts_lowpass_design_t *d, double f, double *mag, double *delay);

void fts_lowpass_init(fts_lowpass *lp, const fts_lowpass_design_t *d);
void fts_lowpass_reset(fts_lowpass *lp);
/* Filters one sample of every channel; in and out may alias. */
void fts_lowpass_step(fts_lowpass *lp, const double in[FTS_CH], double out[FTS_CH]);

/* Moving mean over the last n samples (1 = pass-through). While fewer
 * than n samples arrived, the mean of those there are. */
typedef struct {
    int n, count, head;
    double buf[FTS_MEAN_MAX][FTS_CH];
} fts_mean;

/* FTS_FILTER_OK, or FTS_FILTER_EINVAL for n outside 1..FTS_MEAN_MAX. */
int fts_mean_init(fts_mean *m, int n);
void fts_mean_reset(fts_mean *m);
void fts_mean_step(fts_mean *m, const double in[FTS_CH], double out[FTS_CH]);

#ifdef __cplusplus
}
#endif

#endif
