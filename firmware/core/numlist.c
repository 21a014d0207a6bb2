/*
 * numlist.c - see numlist.h.
 */
#include "numlist.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

int numlist_parse(const char *text, int count, double *out)
{
    const char *s = text;
    for (int i = 0; i < count; i++) {
        char *end;
        errno = 0;
        double v = strtod(s, &end);
        if (end == s || errno == ERANGE || !isfinite(v))
            return NUMLIST_EPARSE;
        out[i] = v;
        s = end;
        while (*s == ' ' || *s == '\t' || *s == ',')
            s++;
    }
    return *s == '\0' ? NUMLIST_OK : NUMLIST_EPARSE;
}
