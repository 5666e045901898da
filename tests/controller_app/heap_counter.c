/// @file heap_counter.c
/// Counting allocator for the test build hf-controller-heapcount: defines malloc, calloc,
/// realloc, free and the memalign family in the executable, so that every heap call of the
/// process -- the controller's own, liblcm's and glib's (shared libraries resolve these names
/// to the executable's definitions first), from any thread (LCM's receive thread included) --
/// is counted, then forwarded to glibc's implementation (__libc_malloc, ...). -Wl,--wrap would
/// only see calls from objects linked statically into the executable, not liblcm's.
/// hf_controller_main.c reads the count at the start and end of its steady-state window.
#include <errno.h>
#include <stddef.h>

/* glibc's allocator entry points (exported by libc.so.6). */
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t m);
extern void *__libc_realloc(void *p, size_t n);
extern void __libc_free(void *p);
extern void *__libc_memalign(size_t align, size_t n);

unsigned long long hf_heap_calls(void);
void *malloc(size_t n);
void *calloc(size_t n, size_t m);
void *realloc(void *p, size_t n);
void free(void *p);
void *memalign(size_t align, size_t n);
void *aligned_alloc(size_t align, size_t n);
int posix_memalign(void **out, size_t align, size_t n);
void *valloc(size_t n);

static unsigned long long g_calls;

static void count(void)
{
    (void)__atomic_fetch_add(&g_calls, 1ULL, __ATOMIC_RELAXED);
}

unsigned long long hf_heap_calls(void)
{
    return __atomic_load_n(&g_calls, __ATOMIC_RELAXED);
}

void *malloc(size_t n)
{
    count();
    return __libc_malloc(n);
}

void *calloc(size_t n, size_t m)
{
    count();
    return __libc_calloc(n, m);
}

void *realloc(void *p, size_t n)
{
    count();
    return __libc_realloc(p, n);
}

void free(void *p)
{
    count(); /* free(NULL) too: the count is of calls, not of blocks */
    __libc_free(p);
}

void *memalign(size_t align, size_t n)
{
    count();
    return __libc_memalign(align, n);
}

void *aligned_alloc(size_t align, size_t n)
{
    count();
    return __libc_memalign(align, n);
}

int posix_memalign(void **out, size_t align, size_t n)
{
    count();
    void *p = __libc_memalign(align, n);
    if (p == NULL) {
        return ENOMEM;
    }
    *out = p;
    return 0;
}

void *valloc(size_t n)
{
    count();
    return __libc_memalign(4096, n);
}
