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
        <location filename="../app/cli/bench_command.cpp" line="23"/>
        <source>Length of timed loops (default 1).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="23"/>
        <source>s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="35"/>
        <source>give exactly one benchmark name, or --list</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="39"/>
        <source>unknown benchmark &apos;%1&apos;</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="45"/>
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
        <location filename="../app/cli/config_command.cpp" line="34"/>
        <source>Print the effective configuration (defaults, user file, --config, --set).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="35"/>
        <source>Print every key with its type, default and allowed values (Markdown table).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="40"/>
        <source>unexpected argument &apos;%1&apos;</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="54"/>
        <source>say what to do: --print or --schema</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>Dispatcher</name>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="29"/>
        <source>unknown command &apos;%1&apos;</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="40"/>
        <source>command</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="40"/>
        <source>one of: %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="88"/>
        <source>Show help for sonopilot or for a command.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="89"/>
        <source>Print the version and exit.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="90"/>
        <source>Read configuration from &lt;file&gt;, over the user file.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="90"/>
        <source>file</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="91"/>
        <source>Override one configuration key (repeatable).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="91"/>
        <source>key=value</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="96"/>
        <source>Usage: sonopilot %1 [options]</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="98"/>
        <source>Sonopilot: robot-assisted carotid ultrasound console.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="99"/>
        <source>Usage: sonopilot [options] &lt;command&gt; [command options]</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="100"/>
        <source>Commands:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="104"/>
        <source>Run &apos;sonopilot &lt;command&gt; --help&apos; for a command&apos;s options.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="113"/>
        <source>Try &apos;sonopilot --help&apos;.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="146"/>
        <source>Try &apos;sonopilot %1 --help&apos;.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="149"/>
        <source>error: %1</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>SelfCheckCommand</name>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="20"/>
        <source>Ask every device backend for its status.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="23"/>
        <source>Print one JSON object per backend.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="24"/>
        <source>Fail (exit 1) unless every selected backend is ready.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="29"/>
        <source>unexpected argument &apos;%1&apos;</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="52"/>
        <source>* = selected by the configuration</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="55"/>
        <source>selfcheck: a selected device backend is not ready</source>
        <translation type="unfinished"></translation>
    </message>
</context>
</TS>
