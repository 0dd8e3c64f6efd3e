#pragma once
// Two-lane versions of Vec2 operations for the step's hot loops (internal):
// two vectors at once, their x in one register and their y in another. The
// operations are the same correctly rounded ones as the scalar functions of
// vec2.hpp, lane by lane, so the results are the same bits.
#if defined(__SSE2__)
#include <emmintrin.h>

namespace entrap::lanes {

// a where mask is set, else b.
inline __m128d select(__m128d mask, __m128d a, __m128d b) { return _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b)); }

// clip_norm (vec2.hpp) of the two vectors (x, y), at `limit` in both lanes.
inline void clip_norm(__m128d& x, __m128d& y, __m128d limit) {
  const __m128d n = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(x, x), _mm_mul_pd(y, y)));
  const __m128d over = _mm_cmpgt_pd(n, limit);
  const __m128d f = _mm_div_pd(limit, n);
  x = select(over, _mm_mul_pd(x, f), x);
  y = select(over, _mm_mul_pd(y, f), y);
}

// Two Vec2 stored one after the other (a and b) as their x and y lanes, and back.
inline void split(__m128d a, __m128d b, __m128d& x, __m128d& y) {
  x = _mm_unpacklo_pd(a, b);
  y = _mm_unpackhi_pd(a, b);
}
inline __m128d first_of(__m128d x, __m128d y) { return _mm_unpacklo_pd(x, y); }
inline __m128d second_of(__m128d x, __m128d y) { return _mm_unpackhi_pd(x, y); }

}  // namespace entrap::lanes
#endif
