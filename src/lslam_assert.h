/* The core's internal invariants (internal): the slot and index bounds the data structures keep.
 * Off by default (the firmware pays nothing); -DLSLAM_CHECKED turns them into a trap - the
 * sanitizer and tiny-capacity test builds do - and -DLSLAM_ASSERT(x)=... routes them to a
 * firmware fault handler instead. No I/O either way. */
#ifndef LSLAM_ASSERT_H
#define LSLAM_ASSERT_H

#ifndef LSLAM_ASSERT
#ifdef LSLAM_CHECKED
#define LSLAM_ASSERT(x)                                                                                      \
    do {                                                                                                     \
        if (!(x)) {                                                                                          \
            __builtin_trap();                                                                                \
        }                                                                                                    \
    } while (0)
#else
#define LSLAM_ASSERT(x) ((void)0)
#endif
#endif

#endif /* LSLAM_ASSERT_H */
