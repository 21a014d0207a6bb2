/*
 * numlist.h - a fixed count of numbers from one text value, as the INI
 * files take them: the [section] keys of modicasd's configuration
 * (config.c) and the tool / sensor files of HPL-FTS (fts/fts_tool.c).
 *
 * Syntax: exactly `count` numbers (strtod syntax), each followed by any run
 * of blanks, tabs or commas; leading white space is skipped, nothing else
 * may follow the last number: "1 2 3", "1,2,3", "1, 2, 3," are three.
 *
 * Pure: no allocation, no global state, no locale changes; start-up code.
 */
#ifndef MODICAS_NUMLIST_H
#define MODICAS_NUMLIST_H

#ifdef __cplusplus
extern "C" {
#endif

enum numlist_status {
    NUMLIST_OK = 0,
    NUMLIST_EPARSE = -1         /* not a number, out of range (ERANGE), NaN or
                                   infinite, too few, or something after the last */
};

/* Reads `count` (>= 1) finite numbers from text into out[0..count-1].
 * NUMLIST_OK, or NUMLIST_EPARSE; on failure out[] may hold the numbers read
 * before the bad one, nothing after it. */
int numlist_parse(const char *text, int count, double *out);

#ifdef __cplusplus
}
#endif

#endif
