"""``highalpha serve``: the campaign browser on a local web server."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from highalpha.aero import AeroModel, load_model
from highalpha.cli.common import PREFIX, fail, guarded
from highalpha.cli.correlation import read_records

__all__ = ["find_records", "serve"]

#: Data files a record can be read from (each with its channel map beside it, FILE.yaml).
RECORD_SUFFIXES = (".parquet", ".pq", ".csv", ".h5", ".hdf5", ".mat")


def find_records(places: list[Path]) -> list[Path]:
    """The records of the folders (every data file with its channel map ``FILE.yaml`` beside
    it, at any depth) and the files given; a place that does not exist is refused."""
    found: list[Path] = []
    for place in places:
        if place.is_file():
            found.append(place)
        elif place.is_dir():
            found += sorted(
                p
                for p in place.rglob("*")
                if p.suffix.lower() in RECORD_SUFFIXES
                and p.is_file()
                and p.with_name(p.name + ".yaml").is_file()
            )
        else:
            fail(f"{place}: no such file or folder")
    return list(dict.fromkeys(p.resolve() for p in found))


@guarded
def serve(
    campaign: Annotated[
        list[Path], typer.Argument(help="Campaign folders (records found at any depth) or records.")
    ],
    db: Annotated[
        list[str],
        typer.Option(
            "--db", help="Baseline database (bundled name or folder); a second --db is overlaid."
        ),
    ] = ["f16"],  # noqa: B006 - typer reads the default list, never mutates it
    port: Annotated[int, typer.Option(help="Port to serve on (0: a free port).")] = 5006,
    address: Annotated[
        str, typer.Option(help="Address to bind (default: this computer only).")
    ] = "127.0.0.1",
    save_dir: Annotated[
        Path, typer.Option(help="Folder the edited database versions are saved to.")
    ] = Path("."),
) -> None:
    """Serve the campaign browser: campaign table, test points, across flights, edit preview."""
    from highalpha.browser import BrowserServer, CampaignData, port_free  # panel is optional

    if len(db) > 2:
        fail(f"--db given {len(db)} times; the browser overlays at most two databases")
    if not 0 <= port <= 65535:
        fail(f"--port {port}: not a port number (0..65535)")
    if port and not port_free(address, port):
        fail(f"port {port} on {address} is in use; pass another --port (0: a free one)")
    if not save_dir.is_dir():
        fail(f"--save-dir {save_dir}: no such folder")
    paths = find_records(campaign)
    if not paths:
        fail(f"{', '.join(map(str, campaign))}: no flight records (data files with a channel "
             "map FILE.yaml beside them)")  # fmt: skip
    models: list[AeroModel] = [load_model(name) for name in db]  # verifies every hash
    loaded = read_records(paths, None)
    data = CampaignData.load(loaded, models, save_dir)
    for identifier, error in data.failed.items():
        typer.echo(f"{PREFIX}{identifier}: {error.splitlines()[0][:300]}", err=True)
    server = BrowserServer(data, address, port)
    typer.echo(f"{len(data.ids)} test points; serving on {server.url} (Ctrl-C stops)")
    try:
        server.run()
    except KeyboardInterrupt:
        typer.echo("stopped")
