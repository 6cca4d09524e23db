"""Where a study's figures and data go: ``OUT/figures/NAME.{png,svg}`` and ``OUT/data/NAME.nc``.

Every file is written to a temporary name and renamed into place (:mod:`herringbone.io.atomic`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..io.atomic import save_figure, write_netcdf

__all__ = ["Writer"]


@dataclass
class Writer:
    """Saves figures (PNG shown in the report, SVG linked) and data, returning report-relative paths."""

    out: Path
    figures: list = field(default_factory=list)

    def figure(self, fig, name: str) -> str:
        import matplotlib.pyplot as plt

        png = self.out / "figures" / f"{name}.png"
        try:
            save_figure(fig, png, dpi=200)
            fig.set_layout_engine("none")  # the layout computed for the PNG serves the SVG (figure fractions)
            save_figure(fig, png.with_suffix(".svg"))
        finally:
            plt.close(fig)
        self.figures.append(png)
        return f"figures/{name}.png"

    def data(self, result, name: str) -> str:
        """A Results object with ``to_netcdf``."""
        path = self.out / "data" / f"{name}.nc"
        result.to_netcdf(path)
        return f"data/{name}.nc"

    def data_ds(self, ds, name: str) -> str:
        """An xarray Dataset (attributes that netCDF cannot hold are written as text)."""
        import json

        path = self.out / "data" / f"{name}.nc"
        ds = ds.copy()
        for k, v in list(ds.attrs.items()):
            if not isinstance(v, (str, int, float)):
                ds.attrs[k] = json.dumps(v, default=str)
        write_netcdf(ds, path)
        return f"data/{name}.nc"
