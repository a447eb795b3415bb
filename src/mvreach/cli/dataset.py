"""``mvreach dataset``: generate a dataset of motions from a TOML spec on Dask (:mod:`mvreach.dataset`)."""

from __future__ import annotations

from pathlib import Path

import click

from mvreach.cli.errors import CommandError, library_errors
from mvreach.cli.preflight import Need, check_extras

__all__ = ["dataset_command"]

#: Leading field names of :class:`mvreach.dataset.SpecError` that are command-line options.
_OPTION_FIELDS = {"out": "--out", "workers": "--workers", "spec": "SPEC"}


@click.command("dataset")
@click.argument("spec", required=False, type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Dataset folder (created; its parent must exist): shards/*.parquet and manifest.json.",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Address of a running Dask scheduler (tcp://host:8786); default: a local cluster.",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes of the local cluster [default: one per core].",
)
@click.option("--template", is_flag=True, help="Print an example spec and exit.")
@click.option("--progress/--no-progress", default=True, show_default=True, help="Show a progress bar over shards.")
@library_errors("dataset")
def dataset_command(
    spec: Path | None, out: Path | None, scheduler: str | None, workers: int | None, template: bool, progress: bool
) -> None:
    """Generate the dataset described by the TOML file SPEC into --out DIR (resumable: rerun to complete it).

    Shard k is drawn from its own seed, so the shards are byte-identical whatever the workers. A rerun keeps
    shards whose sha256 matches the manifest and regenerates the others. Read it back with
    `mvreach.dataset.open(DIR)` or `pandas.read_parquet(DIR / "shards")`.
    """
    from mvreach import dataset

    if template:
        click.echo(dataset.TEMPLATE, nl=False)
        return
    if spec is None:
        raise click.UsageError("give SPEC (or --template for an example)")
    if out is None:
        raise click.UsageError("give --out DIR")
    check_extras(Need("dataset", "mvreach dataset"))
    try:
        dataset.check_out(out)
        checked = dataset.load_spec(spec)
        check_extras(Need("dataset", 'format = "zarr"', ("zarr",)) if checked.format == "zarr" else None)
        result = dataset.generate(checked, out, scheduler=scheduler, workers=workers, progress=progress)
    except dataset.SpecError as error:
        field, _, rest = str(error).partition(": ")
        name = _OPTION_FIELDS.get(field, f"spec field {field}")
        raise CommandError(f"{name}: {rest}") from error
    click.echo(
        f"{result.out}: {len(result.generated)} shard(s) generated, {len(result.skipped)} kept "
        f"({checked.count} motions)"
    )
