"""``mvreach dataset``: generate a dataset of motions from a TOML spec on Dask (:mod:`mvreach.dataset`)."""

from __future__ import annotations

from pathlib import Path

import click

from mvreach import dataset
from mvreach._extras import require
from mvreach.cli.errors import CommandError, library_errors
from mvreach.cli.preflight import Need, check_extras

__all__ = ["dataset_command"]

#: Leading field names of :class:`mvreach.dataset.SpecError` that are command-line options.
_OPTION_FIELDS = {"out": "--out", "workers": "--workers", "spec": "SPEC", "scheduler": "--scheduler",
                  "timeout": "--timeout"}  # fmt: skip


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
    help="Address of a running Dask scheduler (tcp://host:8786, tls://host:8786); default: a local cluster. "
    "A scheduler can run any code on this machine (Dask trusts it): give only one you run or trust.",
)
@click.option(
    "--tls-ca-file",
    type=click.Path(dir_okay=False, exists=True, path_type=Path),
    default=None,
    help="With --scheduler tls://...: the CA certificate that signed the scheduler's [default: Dask's "
    "configuration, distributed.comm.tls].",
)
@click.option(
    "--tls-cert",
    type=click.Path(dir_okay=False, exists=True, path_type=Path),
    default=None,
    help="With --scheduler tls://...: this client's certificate (with --tls-key, or a file holding both).",
)
@click.option(
    "--tls-key", type=click.Path(dir_okay=False, exists=True, path_type=Path), default=None, help="Its private key."
)
@click.option(
    "--timeout",
    type=click.FloatRange(min=0, min_open=True, max=1e6),
    default=30.0,
    show_default=True,
    help="Seconds to connect to --scheduler and hear it answer.",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes of the local cluster [default: one per core; at most one per core and per shard].",
)
@click.option("--template", is_flag=True, help="Print an example spec and exit.")
@click.option("--progress/--no-progress", default=True, show_default=True, help="Show a progress bar over shards.")
@library_errors("dataset")
def dataset_command(
    spec: Path | None,
    out: Path | None,
    scheduler: str | None,
    tls_ca_file: Path | None,
    tls_cert: Path | None,
    tls_key: Path | None,
    timeout: float,
    workers: int | None,
    template: bool,
    progress: bool,
) -> None:
    """Generate the dataset described by the TOML file SPEC into --out DIR (resumable: rerun to complete it).

    Shard k is drawn from its own seed, so the shards are byte-identical whatever the workers. A rerun keeps
    shards whose sha256 matches the manifest and regenerates the others; it refuses a folder holding shards of
    another spec, of another mvreach version, of a changed URDF or preset file, or shards no manifest accounts
    for. Every motion rule of the spec is checked before any work. Read it back with `mvreach.dataset.open_dataset(DIR)`
    (the shards the manifest lists, each checked against its sha256).
    """
    if template:
        click.echo(dataset.TEMPLATE, nl=False)
        return
    if spec is None:
        raise click.UsageError("give SPEC (or --template for an example)")
    if out is None:
        raise click.UsageError("give --out DIR")
    check_extras(Need("dataset", "mvreach dataset"))
    tls = {"tls_ca_file": tls_ca_file, "tls_client_cert": tls_cert, "tls_client_key": tls_key}
    if any(tls.values()) and scheduler is None:
        raise click.UsageError("--tls-ca-file, --tls-cert and --tls-key need --scheduler tls://...")
    try:
        dataset.check_out(out)
        checked = dataset.load_spec(spec)
        check_extras(Need("dataset", 'format = "zarr"', ("zarr",)) if checked.format == "zarr" else None)
        result = dataset.generate(
            checked, out, scheduler=scheduler, workers=workers, progress=progress, security=_security(tls),
            timeout=timeout,
        )  # fmt: skip
    except (dataset.SpecError, ConnectionError) as error:
        field, _, rest = str(error).partition(": ")
        name = _OPTION_FIELDS.get(field, f"spec field {field}")
        raise CommandError(f"{name}: {rest}") from error
    on = f" on {result.workers} local worker(s)" if result.workers is not None else ""
    click.echo(
        f"{result.out}: {len(result.generated)} shard(s) generated{on}, {len(result.skipped)} kept "
        f"({checked.count} motions)"
    )


def _security(tls: dict[str, Path | None]) -> object:
    """A ``distributed.Security`` of the TLS files given (encryption required), or None: Dask's configuration."""
    if not any(tls.values()):
        return None
    distributed = require("distributed", "dataset", "mvreach datasets")
    files = {key: str(value) for key, value in tls.items() if value is not None}
    return distributed.Security(require_encryption=True, **files)
