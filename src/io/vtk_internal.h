/* The VTK writer handle and its encoder, shared by vtk.c and vtk_grid.c. */
#ifndef GRANULA_VTK_INTERNAL_H
#define GRANULA_VTK_INTERNAL_H

#include "io.h"

#include <stdarg.h>
#include <zlib.h>

/* Uncompressed block size: vtkZLibDataCompressor's default (32 KiB). */
#define GRANULA__VTK_BLOCK 32768u
#define GRANULA__VTK_SCRATCH 4

struct granula_vtk {
  granula_ctx *ctx;
  int level;          /* 0 = uncompressed, 1..9 zlib level */
  int oom;            /* an allocation failed while building the current file */
  granula__buf xml;   /* the XML text before the appended data */
  granula__buf app;   /* the appended data */
  void *scratch[GRANULA__VTK_SCRATCH];
  size_t scratch_cap[GRANULA__VTK_SCRATCH];
  uint64_t *csize;    /* compressed block sizes of the array being encoded */
  size_t csize_cap;
  z_stream **zs;      /* one deflate stream per worker, reused */
  int nzs;
};

int granula__vtk_encode(granula_vtk *v, const void *data, size_t nbytes, uint64_t *offset);
void *granula__vtk_scratch(granula_vtk *v, int slot, size_t nbytes);
/* Start a file of the given VTK type (resets the buffers). */
void granula__vtk_begin(granula_vtk *v, const char *type);
/* Append a line of XML (short: < 512 characters). */
void granula__vtk_xml(granula_vtk *v, const char *fmt, ...) GRANULA__PRINTF(2, 3);
/* Encode an array and append its DataArray element. */
void granula__vtk_array(granula_vtk *v, const char *indent, const char *type, const char *name, int ncomp,
                        const void *data, size_t nbytes);
/* FieldData with the Float64 TimeValue. */
void granula__vtk_time(granula_vtk *v, const char *indent, double t);
/* Close the element `type`, then write XML, appended data and tail. */
int granula__vtk_finish(granula_vtk *v, const char *who, const char *type, granula_write_fn write, void *user);

#endif
