/* Minimal SVG writer for maps, paths and tables of ratios (no dependency). */
#ifndef LSLAM_TOOLS_SVG_H
#define LSLAM_TOOLS_SVG_H

#include <stddef.h>

enum { SVG_LINE = 0, SVG_DOTS = 1, SVG_CROSS = 2, SVG_DASH = 3 };

typedef struct {
    const double *xy; /* x at xy[i * stride], y at xy[i * stride + 1] */
    size_t n;
    size_t stride;
    int style;
    const char *color;
    const char *label;
} svg_layer_t;

/* a map/path plot with equal axes and a legend; 0 on success */
int svg_plot(const char *file, const char *title, const svg_layer_t *layers, size_t n_layers);
/* the same with the axes' labels */
int svg_plot_axes(const char *file, const char *title, const char *xlabel, const char *ylabel, const svg_layer_t *layers,
                  size_t n_layers);

/* a table of ratios as coloured cells (green < 1 < red), with row and column labels; lo, hi (may
 * be NULL): each cell's interval - a cell whose interval holds 1 is drawn grey with it */
int svg_heatmap(const char *file, const char *title, const char *const *rows, size_t n_rows,
                const char *const *cols, size_t n_cols, const double *values, const double *lo, const double *hi,
                const char *note);

#endif
