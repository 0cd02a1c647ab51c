<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="en">
<context>
    <name>BenchCommand</name>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="17"/>
        <source>Run a benchmark and print its figures.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="20"/>
        <source>name</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="20"/>
        <source>The benchmark to run (see --list).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="20"/>
        <source>NAME</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="21"/>
        <source>List the benchmarks.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="22"/>
        <source>Print the figures as one JSON object.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="24"/>
        <source>s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="24"/>
        <source>Length of timed loops (default: the benchmark&apos;s own, see --list).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="36"/>
        <source>give exactly one benchmark name, or --list</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="40"/>
        <source>unknown benchmark &apos;%1&apos;</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="47"/>
        <source>--seconds: &apos;%1&apos; is not a duration in (0, 3600]</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>ConfigCommand</name>
    <message>
        <location filename="../app/cli/config_command.cpp" line="30"/>
        <source>Print the effective configuration or its schema.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="35"/>
        <source>Print the effective configuration (defaults, user file, --config, --set).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="37"/>
        <source>Print every key with its type, default and allowed values (Markdown table).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="42"/>
        <source>unexpected argument &apos;%1&apos;</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="56"/>
        <source>say what to do: --print or --schema</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>DetectCommand</name>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="114"/>
        <source>Analyse B-mode images: CCA section, LI/MA, intima score (one JSON line per image).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="118"/>
        <source>images</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="118"/>
        <source>Image files to analyse.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="118"/>
        <source>IMAGE...</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="119"/>
        <source>Image area: auto, or x,y,w,h (default: ultrasound.roi).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="119"/>
        <source>area</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="121"/>
        <source>Pixel spacing in mm (default: ultrasound.spacing_mm).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="121"/>
        <source>mm</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="122"/>
        <source>Write an overlay PNG per image into &lt;dir&gt;.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="122"/>
        <source>dir</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="127"/>
        <source>give at least one image</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>Dispatcher</name>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="32"/>
        <source>unknown command &apos;%1&apos;</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="43"/>
        <source>command</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="43"/>
        <source>one of: %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="91"/>
        <source>Show help for sonopilot or for a command.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="92"/>
        <source>Print the version and exit.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="93"/>
        <source>Read configuration from &lt;file&gt;, over the user file.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="93"/>
        <source>file</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="94"/>
        <source>Override one configuration key (repeatable).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="94"/>
        <source>key=value</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="99"/>
        <source>Usage: sonopilot %1 [options]</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="102"/>
        <source>Sonopilot: robot-assisted carotid ultrasound console.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="103"/>
        <source>Usage: sonopilot [options] &lt;command&gt; [command options]</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="104"/>
        <source>Commands:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="108"/>
        <source>Run &apos;sonopilot &lt;command&gt; --help&apos; for a command&apos;s options.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="117"/>
        <source>Try &apos;sonopilot --help&apos;.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="152"/>
        <source>Try &apos;sonopilot %1 --help&apos;.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="155"/>
        <source>error: %1</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>ScanCommand</name>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="54"/>
        <source>Run the autonomous probe sequence on virtual patients (headless), or merge shard outputs.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="59"/>
        <source>merge</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="59"/>
        <source>merge FILE...: join the JSON lines of shards.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="60"/>
        <source>[merge FILE...]</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="61"/>
        <source>Run without the console (the only mode of this command so far).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="63"/>
        <source>Subject or cohort file (default: a drawn cohort, see --count).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="63"/>
        <source>file</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="64"/>
        <source>Without --subjects: subjects of the default cohort (1-10000).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="65"/>
        <source>N</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="66"/>
        <source>Without --subjects: draw a hard cohort.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="67"/>
        <source>Run on the steady clock with the pipeline&apos;s threads (one subject at a time), not as fast as the CPU allows.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="69"/>
        <source>Press Stop this many seconds after Start.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="69"/>
        <source>s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="71"/>
        <source>Seed of the drawn cohort, or a new speckle seed for every subject.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="71"/>
        <source>S</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="73"/>
        <source>Write each subject&apos;s transitions and frame results to DIR.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="73"/>
        <source>dir</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="74"/>
        <source>Run every N-th subject starting at K (0-based).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="74"/>
        <source>K/N</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="77"/>
        <source>Subjects run at once (headless; default: the CPU&apos;s threads).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="77"/>
        <source>n</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>SelfCheckCommand</name>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="21"/>
        <source>Ask every device backend for its status.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="24"/>
        <source>Print one JSON object per backend.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="25"/>
        <source>Fail (exit 1) unless every selected backend is ready.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="30"/>
        <source>unexpected argument &apos;%1&apos;</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="62"/>
        <source>* = selected by the configuration</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="65"/>
        <source>selfcheck: a selected device backend is not ready</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>SimulateCommand</name>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="33"/>
        <source>what</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="38"/>
        <source>Number of subjects (1-100000).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="38"/>
        <source>N</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="39"/>
        <source>Random seed (non-negative integer).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="39"/>
        <source>S</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="40"/>
        <source>Cohort file to write.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="40"/>
        <location filename="../app/cli/simulate_command.cpp" line="42"/>
        <source>file</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="41"/>
        <source>Draw from the tails and add confounders and motion events.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="42"/>
        <source>Subject or cohort file (frame: its first subject).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="44"/>
        <source>Probe pose x,y,z,rx,ry,rz in mm and degrees, patient frame (default: over the CCA, normal to the skin, just touching).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="46"/>
        <location filename="../app/cli/simulate_command.cpp" line="50"/>
        <source>pose</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="47"/>
        <source>Time in seconds (pulsation, breathing, motion events).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="47"/>
        <source>s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="53"/>
        <source>rgbd: frames to write at 30 frames/s (1-10000).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="54"/>
        <source>rgbd: lying (a ceiling camera) or sitting (a tripod camera).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="55"/>
        <source>posture</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="57"/>
        <source>rgbd: other people crossing the scene (0-4).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="71"/>
        <source>say what to simulate: cohort, frame, sweep or rgbd</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="176"/>
        <source>wrote %1 RGB-D frames to %2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="209"/>
        <source>rendered a strip of %1 frames: %2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="145"/>
        <source>rendered %1: contact %2%, indentation %3 mm, plane %4 mm from the CCA axis</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="84"/>
        <source>--out FILE is required</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="50"/>
        <source>sweep: the last pose x,y,z,rx,ry,rz (the first is --probe).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="29"/>
        <source>Virtual patients: write a cohort of subjects, or render B-mode frames.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="34"/>
        <source>cohort: draw subjects from the physiological ranges; frame: render one B-mode frame; sweep: a strip of frames along a path.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="37"/>
        <source>cohort|frame|sweep</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="51"/>
        <source>sweep: frames along the path (2-64).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="51"/>
        <location filename="../app/cli/simulate_command.cpp" line="53"/>
        <location filename="../app/cli/simulate_command.cpp" line="57"/>
        <source>n</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="96"/>
        <source>wrote %1 subjects to %2</source>
        <translation type="unfinished"></translation>
    </message>
</context>
</TS>
