// Symbol visibility: entrap's libraries are compiled with hidden symbols
// (so a shared build exports only its public interface); every public
// header wraps its declarations in ENTRAP_PUBLIC_BEGIN / ENTRAP_PUBLIC_END.
#pragma once

#if defined(__GNUC__) || defined(__clang__)
#define ENTRAP_PUBLIC_BEGIN _Pragma("GCC visibility push(default)")
#define ENTRAP_PUBLIC_END _Pragma("GCC visibility pop")
#else
#define ENTRAP_PUBLIC_BEGIN
#define ENTRAP_PUBLIC_END
#endif
