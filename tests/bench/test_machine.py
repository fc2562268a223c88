"""What a benchmark ran on: the CPU record, torch's BLAS, and the line the speed page prints."""

from navbench.bench.machine import cpu_info, machine_info, machine_line, torch_blas
from navbench.bench.markdown import readme_block

INTEL = """processor\t: 0
vendor_id\t: GenuineIntel
cpu family\t: 6
model\t\t: 143
model name\t: Intel(R) Xeon(R) Platinum 8480+
flags\t\t: fpu sse4_2 fma avx2 avx512f avx512bw avx512_vnni avx512_bf16 amx_tile
processor\t: 1
vendor_id\t: GenuineIntel
model name\t: another
"""


def test_the_cpu_record_names_the_first_processor_and_the_flags_that_pick_kernels():
    info = cpu_info(INTEL)
    assert info["model"] == "Intel(R) Xeon(R) Platinum 8480+"
    assert (info["vendor"], info["family"], info["model_number"]) == ("GenuineIntel", "6", "143")
    assert info["flags"] == [
        "sse4_2", "fma", "avx2", "avx512f", "avx512bw", "avx512_vnni", "avx512_bf16", "amx_tile"
    ]  # fmt: skip
    assert cpu_info("vendor_id : AuthenticAMD\nflags : sse4_2 avx2\n")["flags"] == [
        "sse4_2",
        "avx2",
    ]


def test_torch_s_blas_is_read_from_its_build_configuration():
    mkl = (
        "  - Intel(R) oneAPI Math Kernel Library Version 2024.2-Product Build\n BLAS_INFO=mkl, X=1"
    )
    assert torch_blas(mkl) == "mkl 2024.2"
    assert torch_blas("BLAS_INFO=open, LAPACK_INFO=open") == "open"
    assert torch_blas("") == "unknown"


def test_this_machine_s_record_and_the_speed_page_s_line():
    info = machine_info()
    assert info["torch_cpu_capability"] in {"DEFAULT", "AVX2", "AVX512", "ZVECTOR", "VSX"}
    assert info["torch_threads"] >= 1 and info["cpu"]["cores"] >= 1
    line = machine_line(info)
    assert info["cpu"]["model"] in line and info["torch_blas"] in line
    assert f"stacked products: {info['products']}" in line
    assert info["products"] == "torch" or info["products"].startswith("OpenBLAS")
    older = {k: v for k, v in info.items() if k != "products"}  # a record from before
    assert machine_line(older) == line.split("; stacked products")[0]
    block = readme_block(
        {"vector": {"1": 1.0}, "single": 1.0},
        {"navbench": {"1": 1.0}, "floor": {}, "threads": {}, "machine": info},
        "0123456789",
    )
    assert f"on {line} (medians" in block
