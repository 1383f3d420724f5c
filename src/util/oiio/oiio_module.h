/* SPDX-License-Identifier: MIT
 * The OpenImageIO module's C interface (oiio_module.cpp), which src/util/image_io.cpp loads with
 * dlopen. The ABI number changes with any change here; a module of another number is refused. */
#pragma once
#include <stddef.h>

#define CUBERELIEF_OIIO_ABI 1

#ifdef __cplusplus
extern "C" {
#endif

typedef struct CubereliefImageDesc {
  int width;
  int height;
  int channels;
  int is_float;             /* pixels are float32, else uint8 */
  const char* const* names; /* `channels` channel names, or null for the format's default */
  int alpha_channel;        /* index of the alpha channel, or -1 */
  const char* compression;  /* e.g. "zip" for EXR, or null */
  const char* software;     /* the "Software" attribute, or null */
} CubereliefImageDesc;

/* Memory for width * height * channels floats, once the image's header is known; null fails. */
typedef float* (*CubereliefImageBuffer)(void* context, int width, int height, int channels,
                                        const char* const* names);

typedef int (*CubereliefOiioAbiFn)(void);
/* 0 on success; else -1 with the reason in error (at most errorSize bytes with its '\0'). */
typedef int (*CubereliefOiioWriteFn)(const char* path, const CubereliefImageDesc* desc,
                                     const void* pixels, char* error, size_t errorSize);
typedef int (*CubereliefOiioReadFn)(const char* path, void* context, CubereliefImageBuffer buffer,
                                    char* error, size_t errorSize);

int cuberelief_oiio_abi(void);
int cuberelief_oiio_write(const char* path, const CubereliefImageDesc* desc, const void* pixels,
                          char* error, size_t errorSize);
int cuberelief_oiio_read(const char* path, void* context, CubereliefImageBuffer buffer, char* error,
                         size_t errorSize);

#ifdef __cplusplus
}
#endif
