/*
 * spsc.c - see spsc.h.
 */
#include "spsc.h"

#include <string.h>

int spsc_init(spsc_queue *q, void *storage, size_t elem_size, uint32_t capacity)
{
    if (!q || !storage || elem_size == 0 || capacity < 2 || (capacity & (capacity - 1)))
        return -1;
    q->buf = storage;
    q->elem_size = elem_size;
    q->mask = capacity - 1;
    atomic_init(&q->head, 0);
    atomic_init(&q->tail, 0);
    atomic_init(&q->dropped, 0);
    return 0;
}

int spsc_push(spsc_queue *q, const void *elem)
{
    uint32_t head = atomic_load_explicit(&q->head, memory_order_relaxed);
    uint32_t tail = atomic_load_explicit(&q->tail, memory_order_acquire);
    if (head - tail > q->mask)
        return 0;
    memcpy(q->buf + (size_t)(head & q->mask) * q->elem_size, elem, q->elem_size);
    atomic_store_explicit(&q->head, head + 1, memory_order_release);
    return 1;
}

void spsc_push_overwrite(spsc_queue *q, const void *elem)
{
    while (!spsc_push(q, elem)) {
        /* Full: advance the tail past the oldest element. A concurrent pop
         * may race for the same element; the CAS lets exactly one win. */
        uint32_t tail = atomic_load_explicit(&q->tail, memory_order_acquire);
        if (atomic_compare_exchange_weak_explicit(&q->tail, &tail, tail + 1,
                                                  memory_order_acq_rel,
                                                  memory_order_relaxed))
            atomic_fetch_add_explicit(&q->dropped, 1, memory_order_relaxed);
    }
}

int spsc_pop(spsc_queue *q, void *out)
{
    for (;;) {
        uint32_t tail = atomic_load_explicit(&q->tail, memory_order_relaxed);
        uint32_t head = atomic_load_explicit(&q->head, memory_order_acquire);
        if (tail == head)
            return 0;
        memcpy(out, q->buf + (size_t)(tail & q->mask) * q->elem_size, q->elem_size);
        /* Claim it; if the producer overwrote (advanced tail) meanwhile, the
         * copy may be torn: retry with the new tail. */
        if (atomic_compare_exchange_strong_explicit(&q->tail, &tail, tail + 1,
                                                    memory_order_acq_rel,
                                                    memory_order_relaxed))
            return 1;
    }
}

uint32_t spsc_count(const spsc_queue *q)
{
    uint32_t head = atomic_load_explicit(&((spsc_queue *)q)->head, memory_order_acquire);
    uint32_t tail = atomic_load_explicit(&((spsc_queue *)q)->tail, memory_order_acquire);
    return head - tail;
}
